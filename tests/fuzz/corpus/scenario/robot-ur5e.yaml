# The paper case (10, 60, 100) deg with the camera carried by a UR5e (paper §V): eq. 22 on
# the joints, PI velocity drives, stick/slip friction, MuJoCo dynamics at 0.5 ms, ᵉJ_e
# refreshed every control tick. Ideal pose (fast); the comparison with the free-flying
# camera is in summary.json (free_flying_*, *_ratio). sim/robot_settings.h documents every
# key of `robot:`.
name: robot-ur5e
desired_depth_m: 0.5
initial:
  paper_case: [10, 60, 100]
modes: [gain, pwm, pfm]
robot:
  model: ur5e
  X_EC: [0.0, 0.05, 0.08, 0.0, 0.0, 0.0]   # offset mount: ᶜV_e has its skew term
  physics_step: 0.0005
  drive: {mode: pi}
  friction_scale: 1.0
  jacobian_refresh: tick
  gravity_compensation: gravity
# Through rendered images instead (slower; the case leaves the 640x480 field of view, see
# default.yaml, so use (10, 10, 180) there):
# vision:
#   target: paper-dots
#   camera: default-640x480
#   noise_sigma: 2.0
