# The benchmark of issue 23 (3): keeping the target in view (`pulsevs visibility`, see
# studies/visibility_study.h). The paper cases that start in view with the default 640x480
# camera (9 of 12: the (60, 60, .) cases start 85 deg off the optical axis) and 200 seeded
# random initial poses wholly in view at t = 0 (20 px inside the image), through rendered
# images (default.yaml), for every strategy and mode. Each row of visibility.md says how
# many runs converged without losing a frame or a feature; strategy none is the baseline.
#
#   build/bin/pulsevs visibility assets/studies/visibility.yaml --out out/visibility --jobs 2
base: ../scenarios/default.yaml
strategies: [none, switched, hybrid, barrier]
modes: [gain, pwm, pfm]
paper_cases: in-view
random:
  count: 200
  seed: 1
  max_rotation_z_deg: 180   # phi_z ~ U[-180, 180] deg about the optical axis
  max_tilt_deg: 60          # tilt ~ U[0, 60] deg about a uniform axis of the image plane
  max_translation_m: 0.2    # x, y ~ U[-0.2, 0.2] m beyond the paper's turn about the target
  max_depth_m: 0.25         # z ~ U[-0.25, 0.25] m
  in_view_px: 20            # every feature at least this far inside the image at t = 0
max_time_s: 20              # each run's length; runs stop once converged
