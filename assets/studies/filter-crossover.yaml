# The ripple/noise crossover with and without the filter (issue 22; the instant-shutter
# study without it is noise.yaml): the gain run's deviation from the ideal noise-free gain
# run (epsilon_table_vs_ideal_gain) against each mode's ripple (its epsilon_table at σ 0),
# case (10, 10, 100), 4 seeds, 8 s, each frame's estimate held (none) or the EKF's (ekf).
# Run: pulsevs vary assets/studies/filter-crossover.yaml --out out/filter-crossover
base: ../scenarios/default.yaml
vary:
  vision.filter: [none, ekf]
  vision.seed: [1, 2, 3, 4]
  vision.noise_sigma: [0, 2, 8, 16, 32, 64, 96]
set:
  initial.paper_case: [10, 10, 100]
  run.max_time_s: 8
  vision.dump_images_every: 0
  vision.report_pose_errors: true
table: [epsilon_table, epsilon_table_vs_ideal_gain, pose_error_rms_m, status]
