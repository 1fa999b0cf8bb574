# Latency through images without the filter (issue 22, the baseline of filter-latency.yaml):
# frames 0 to 3 frame periods late (40 ms each), each estimate held (hold), propagated with
# the twists commanded since its capture (predict) or extrapolated by the dual-rate
# polynomial holds (poly1, poly2); the free-flying camera, paper-dots at σ 8, case
# (10, 10, 30), 8 s.
# Run: pulsevs vary assets/studies/filter-latency-holds.yaml --out out/filter-latency-holds
base: ../scenarios/default.yaml
vary:
  control.pose_refresh: [hold, predict, poly1, poly2]
  control.latency_frames: [0, 1, 2, 3]
set:
  initial.paper_case: [10, 10, 30]
  modes: [gain, pwm]
  run.max_time_s: 8
  vision.noise_sigma: 8
  vision.dump_images_every: 0
  vision.report_pose_errors: true
table: [status, convergence_time_s, final_translation_error_m, final_rotation_error_rad,
        epsilon_table, epsilon_table_vs_ideal_gain, pose_error_rms_m]
