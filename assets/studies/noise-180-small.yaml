# Noise sensitivity of PWM and PFM ripple through the vision loop, on the default
# scenario's case (10, 10, 180) deg: additive Gaussian pixel noise sigma in gray levels,
# 3 seeds each, gain / PWM / PFM in one experiment per grid point (so the ripple of each
# modulated run is measured against the gain-tuning run with the same noise sequence, and
# every mode against the ideal noise-free gain run).
#
#   pulsevs sweep assets/studies/noise-180-small.yaml --out out/noise-small --jobs 2 --plot
#
# 12 grid points x 3 modes = 36 rows. Each point runs 8 s simulated per mode (the paper's
# N ticks for this case is shorter; 8 s shows the steady ripple), about 10 s of CPU.
base: ../scenarios/default.yaml
grid:
  modes: [gain, pwm, pfm]
  noise_sigma: [0, 1, 2, 4]
  seeds: [1, 2, 3]
max_time_s: 8.0
