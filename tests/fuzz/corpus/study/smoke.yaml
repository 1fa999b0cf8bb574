# A tiny study for tests and for trying `pulsevs sweep`: 1 case, sigma {0, 2}, 2 seeds,
# 1 s simulated per mode (4 grid points x 3 modes = 12 rows, a few seconds in all).
base: ../scenarios/default.yaml
grid:
  cases: [[10, 10, 30]]
  modes: [gain, pwm, pfm]
  noise_sigma: [0, 2]
  blur_sigma_px: [0.5]
  seeds: {first: 1, count: 2}
max_time_s: 1.0
