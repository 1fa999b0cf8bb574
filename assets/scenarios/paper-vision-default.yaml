# The paper scenario through rendered images on the default camera, for
# `pulsevs table --vision --scenario assets/scenarios/paper-vision-default.yaml`: every setting
# of paper-vision.yaml, but the paper-dots target seen by default-640x480 (43.6° x 33.4°) and the
# features kept in its image by a visibility strategy (control/visibility.h). With the strategy
# the table runs every case whose features all start in the image (9 of 12: the (60, 60, ·)
# cases start out of view and are listed with the reason). The strategy is a placeholder until
# the visibility benchmark has named the best one.
name: paper-vision-default
target:
  side_m: 0.1
desired_depth_m: 0.5
time:
  ts: 0.002
  tbar: 0.040
control:
  lambda: 1.0
  e_final: 1.0e-3
  quantization: nearest
  pose_refresh: hold
  latency_frames: 0
  lost_policy: hold
  visibility: barrier
  visibility_margin_px: 30   # the dots' own image radius (14 px at the goal) and PWM's ripple
run:
  max_time_s: 0            # the paper's N ticks, as the table does (a constrained run may need more)
  stop_on_converge: false
modes: [gain, pwm, pfm]
vision:
  target: paper-dots
  camera: default-640x480
  noise_sigma: 2.0
  blur_sigma_px: 0.5
  drop_probability: 0.0
  seed: 1
  dump_images_every: 0
  msaa: 4                  # without it the rendering's centre bias reaches PFM's smallest ripple
