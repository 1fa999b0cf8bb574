# The baseline of filter-ur5e.yaml (issue 22): the same UR5e through rendered images
# (paper-dots, σ 8, encoders of 2^18 counts), case (10, 10, 30), 6 s, without the filter,
# each frame's estimate held (hold) or propagated with the commanded twists (predict).
# Run: pulsevs vary assets/studies/filter-ur5e-none.yaml --out out/filter-ur5e-none
base: ../scenarios/robot-ur5e.yaml
vary:
  control.pose_refresh: [hold, predict]
set:
  initial.paper_case: [10, 10, 30]
  modes: [gain, pwm]
  run.max_time_s: 6
  robot.encoder.counts_per_rev: 262144
  vision.target: paper-dots
  vision.camera: default-640x480
  vision.noise_sigma: 8
  vision.blur_sigma_px: 0.5
  vision.dump_images_every: 0
  vision.report_pose_errors: true
table: [status, final_translation_error_m, final_rotation_error_rad, pose_error_rms_m,
        epsilon_table, camera_band_rms_v]
