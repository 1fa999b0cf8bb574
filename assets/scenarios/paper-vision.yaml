# The paper scenario through rendered images, for `pulsevs table --vision`: every setting of
# paper.yaml, the paper-dots target seen by the wide camera (wide-1280x960: 90° x 73.7°, so
# that the cases whose plate faces the camera stay in view), image noise σ = 2 gray levels
# and 0.5 px blur as in default.yaml. The table gives the cases; noise and blur can be set
# to 0 for the noise-free comparison with the ideal table.
name: paper-vision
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
run:
  max_time_s: 0            # the paper's N ticks
modes: [gain, pwm, pfm]
vision:
  target: paper-dots
  camera: wide-1280x960
  noise_sigma: 2.0
  blur_sigma_px: 0.5
  drop_probability: 0.0
  seed: 1
  dump_images_every: 0
  msaa: 4                  # without it the rendering's centre bias reaches PFM's smallest ripple
