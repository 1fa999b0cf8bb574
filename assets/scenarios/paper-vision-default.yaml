# The paper scenario through rendered images on the default camera, for
# `pulsevs table --vision --scenario assets/scenarios/paper-vision-default.yaml`: every setting
# of paper-vision.yaml, but the paper-dots target seen by default-640x480 (43.6° x 33.4°) and the
# features kept in its image by a visibility strategy (control/visibility.h). With the strategy
# the table runs every case whose features all start in the image (9 of 12: the (60, 60, ·)
# plates start 85° off the optical axis and are listed with the reason). The strategy is the
# barrier (the nearest twist that keeps every feature's outline off the margin): in the
# benchmark (docs/studies.md "Keeping the target in view") every strategy converged on all 9
# cases and 200 random poses without losing a frame; the barrier keeps exactly the margin,
# changes the command least after the switched strategy (6-8 % of the ticks) and, unlike the
# switched strategy, sent no modulated run down another branch than its gain run's there.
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
  visibility_margin_px: 30   # of the discs' outlines: PWM's ripple, estimation error, the detector's ring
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
