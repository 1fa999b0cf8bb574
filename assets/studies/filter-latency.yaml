# Latency through images with the filter (issue 22; without it: filter-latency-holds.yaml):
# frames 0 to 3 frame periods late, each applied by the EKF at its capture instant; the
# controller takes the filter's estimate at each period's start (hold) or every tick
# (predict). The free-flying camera, paper-dots at σ 8, case (10, 10, 30), 8 s.
# Run: pulsevs vary assets/studies/filter-latency.yaml --out out/filter-latency
base: ../scenarios/default.yaml
vary:
  control.pose_refresh: [hold, predict]
  control.latency_frames: [0, 1, 2, 3]
set:
  initial.paper_case: [10, 10, 30]
  modes: [gain, pwm]
  run.max_time_s: 8
  vision.noise_sigma: 8
  vision.dump_images_every: 0
  vision.filter: ekf
table: [status, convergence_time_s, final_translation_error_m, final_rotation_error_rad,
        epsilon_table, epsilon_table_vs_ideal_gain, pose_error_rms_m, filter_error_rms_m,
        filter_nees_mean, filter_gated]
