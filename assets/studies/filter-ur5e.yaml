# The pose filter on the arm (issue 22): the UR5e carries the camera through rendered
# images (paper-dots, σ 8 gray levels); the EKF predicts from the twist the controller
# commanded, or from the arm's sensing (forward kinematics of its encoder readings, 2^18
# counts a turn), against no filter. The commanded twist is not what an arm with PI drives,
# friction and elastic joints does: its residual shows as innovations (filter_nees_mean,
# filter_gated). Case (10, 10, 30), 6 s, pose refreshed every tick (predict).
# Run: pulsevs vary assets/studies/filter-ur5e.yaml --out out/filter-ur5e --plot
base: ../scenarios/robot-ur5e.yaml
vary:
  vision.ekf.motion: [commanded, sensed]
  vision.ekf.process_noise_w: [0, 0.0001, 0.001, 0.01]
  vision.ekf.process_noise_v: [0, 0.0001, 0.001, 0.01]
set:
  vision.filter: ekf
  initial.paper_case: [10, 10, 30]
  modes: [gain, pwm]
  run.max_time_s: 6
  control.pose_refresh: predict
  robot.encoder.counts_per_rev: 262144
  vision.target: paper-dots
  vision.camera: default-640x480
  vision.noise_sigma: 8
  vision.blur_sigma_px: 0.5
  vision.dump_images_every: 0
  vision.report_pose_errors: true
table: [status, final_translation_error_m, final_rotation_error_rad, pose_error_rms_m,
        filter_error_rms_m, filter_error_rms_rad, filter_nees_mean, filter_gated,
        epsilon_table, camera_band_rms_v]
