# The paper scenario (Muñoz-Benavent et al., RAS 65, 2015, Section IV), as pinned down in
# the method spec §7. `pulsevs table` uses exactly these values by default.
name: paper
target:
  side_m: 0.1            # 4 points at the corners of a 0.1 m square
desired_depth_m: 0.5     # fronto-parallel, centred on the optical axis
time:
  ts: 0.002              # control period, s
  tbar: 0.040            # vision period, s (an integer multiple of ts)
control:
  lambda: 1.0            # 1/s, also the pulse amplitude
  e_final: 1.0e-3        # common final threshold e_N (m and rad)
  quantization: nearest  # duty rounding to multiples of ts/tbar
  duty_v: 0              # 0 = from the gain tuning
  duty_w: 0
  pose_refresh: hold     # pose measured at the start of each vision period, held for tbar
  latency_frames: 0
  lost_policy: hold
run:
  max_time_s: 0          # 0 = exactly the N ticks of eq. 15
  stop_on_converge: false
  converge_threshold: 0   # 0 = 2 e_final (status 'converged' below it at the end)
modes: [gain, pwm, pfm]
