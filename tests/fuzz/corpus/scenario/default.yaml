# The main job: a paper case through the full vision loop (render -> detect -> PnP ->
# decoupled PBVS with gain tuning, PWM and PFM), everything else as in the paper scenario.
#
# Case choice: the issue asks for (10, 60, 180) deg. With the default 640x480 camera
# (fx = 800) that case leaves the field of view: the ideal trajectory of the feature centre
# swings out to x = 0.62 in the normalized plane (the image edge is at 0.4) and the discs
# go up to 329 px outside the image. (10, 60, 100) also leaves it (by 34 px). The closest
# case that stays in view and keeps what makes 180 deg hard (theta = pi exactly, the
# ambiguous half-turn of the square, which the orientation dot of paper-dots resolves) is
# (10, 10, 180). `pulsevs run --case 10,60,180 assets/scenarios/default.yaml` runs the
# original case and reports the frames it loses.
name: default
target:
  side_m: 0.1
desired_depth_m: 0.5
initial:
  paper_case: [10, 10, 180]
time:
  ts: 0.002
  tbar: 0.040
control:
  lambda: 1.0
  e_final: 1.0e-3
  quantization: nearest
  pose_refresh: hold
  latency_frames: 0
  lost_policy: hold        # keep the last estimate when a frame fails
run:
  max_time_s: 0            # the paper's N ticks
modes: [gain, pwm, pfm]
vision:
  target: paper-dots
  camera: default-640x480
  noise_sigma: 2.0         # gray levels of additive Gaussian noise
  blur_sigma_px: 0.5
  drop_probability: 0.0
  seed: 1
  dump_images_every: 25    # one annotated frame per second
