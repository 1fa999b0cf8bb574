# (The earlier small study, σ = 0–4 on (10, 10, 180) only, is noise-180-small.yaml.)
# Ripple against estimation noise, where they cross (issue 12): image noise from none to
# where detection would break, on a case away from θ = π, (10, 10, 100), and on the
# default's (10, 10, 180) as a separate panel (there the first noisy estimate decides which
# way the camera turns). Per mode, epsilon_table_vs_ideal is the true centre's deviation from
# the ideal noise-free gain run; the ripple of a mode is its epsilon_table at σ = 0. The
# crossover σ* is where the gain run's noise-driven deviation reaches a mode's ripple.
#
#   pulsevs sweep assets/studies/noise.yaml --out out/noise --jobs 2 --plot
#
# 2 cases x 8 sigmas x 4 seeds = 64 grid points x 3 modes = 192 rows, 8 s simulated each.
base: ../scenarios/default.yaml
grid:
  cases: [[10, 10, 100], [10, 10, 180]]
  modes: [gain, pwm, pfm]
  noise_sigma: [0, 2, 8, 16, 32, 48, 64, 96]
  blur_sigma_px: [0.5]
  seeds: {first: 1, count: 4}
max_time_s: 8.0
