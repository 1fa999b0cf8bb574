"""The parts on their own (bind_parts.cc): poses as 4x4 arrays X_AB (Drake's monogram
notation: the pose of frame B in frame A, p_A = X_AB @ p_B) or pairs (t, thetau); cameras and
targets as the CLI loads them; the EGL renderer; the vision pipeline's pose estimate with its
covariance; the decoupled PBVS law; gain tuning; the PWM/PFM gain schedules. The maths are the
C++ libraries', not re-implemented here; bad input raises pulsevs.InputError (a ValueError)."""
from ._pulsevs import (  # noqa: F401
    Camera,
    DecoupledPbvs,
    Estimate,
    Estimator,
    GainTuning,
    Renderer,
    RendererError,
    Schedule,
    Target,
    error_norms,
    estimate,
    paper_case_X_CT,
    paper_initial_pose,
    pose,
    read_png,
    t_thetau,
    tune_gains,
    write_png,
)

__all__ = [
    "Camera",
    "DecoupledPbvs",
    "Estimate",
    "Estimator",
    "GainTuning",
    "Renderer",
    "RendererError",
    "Schedule",
    "Target",
    "error_norms",
    "estimate",
    "paper_case_X_CT",
    "paper_initial_pose",
    "pose",
    "read_png",
    "t_thetau",
    "tune_gains",
    "write_png",
]
