# The paper case (10, 60, 100) deg with the camera at the wrist centre of a Cartesian
# gantry with a spherical wrist (assets/robots/gantry-wrist): ᵉJ_e is block-diagonal, so
# the carriages (joints 1–3) carry only the translation channel's pulses and the wrist
# (joints 4–6) only the rotation channel's. Ideal pose (fast). sim/robot_settings.h
# documents every key of `robot:`.
name: robot-gantry
desired_depth_m: 0.5
initial:
  paper_case: [10, 60, 100]
modes: [gain, pwm, pfm]
robot:
  model: gantry-wrist
  camera_at_flange: true
  physics_step: 0.0005
  drive: {mode: pi}
  friction_scale: 1.0
  jacobian_refresh: tick
  gravity_compensation: gravity
# Through rendered images instead (slower):
# vision:
#   target: paper-dots
#   camera: default-640x480
#   noise_sigma: 2.0
