# The crossover on the realistic sensor (camera-crossover.yaml) with and without the filter
# (issue 22): the EMVA camera, 8 ms global exposure, white-paper irradiance 0.0005 to
# 0.08 W/m², case (10, 10, 100), 2 seeds, 8 s.
# Run: pulsevs vary assets/studies/filter-camera-crossover.yaml --out out/filter-camera-crossover
base: ../scenarios/default.yaml
vary:
  vision.filter: [none, ekf]
  vision.seed: [1, 2]
  vision.irradiance_w_m2: [0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.04, 0.08]
set:
  initial.paper_case: [10, 10, 100]
  vision.camera: emva-640x480
  vision.noise_sigma: 0
  vision.exposure_time_s: 0.008
  vision.dump_images_every: 0
  run.max_time_s: 8
table: [epsilon_table, epsilon_table_vs_ideal_gain, pose_error_rms_m, status]
