#pragma once
// Joint friction with a true stick, solved implicitly at the physics step (Eigen only).
//
// Per joint, for a velocity v ≠ 0:
//     τ_f(v) = −[F_c + (F_s − F_c) exp(−(v/v_s)²)] sgn(v) − F_v v          (Stribeck + viscous)
// and at v = 0 any τ_f ∈ [−F_s, F_s] (stick, Karnopp): a joint at rest stays at rest exactly
// until the rest of the load exceeds the breakaway level F_s.
//
// The step. The rest of the simulation gives the end-of-step velocity without friction,
//     b = q̇ + h M⁻¹ (τ − c),
// so that with friction q̇⁺ = b + h M⁻¹ τ_f. The Stribeck magnitude
// μ_i = F_c + (F_s − F_c) exp(−(q̇_i/v_s)²) is taken at the start-of-step velocity (F_s for
// a joint at rest); its sign, the stick/slip choice and the viscous term are implicit in
// q̇⁺. Then q̇⁺ is the unique minimiser of the strictly convex
//     ½ (v − b)ᵀ (M/h) (v − b) + Σ_i (μ_i |v_i| + ½ F_v,i v_i²),
// whose optimality condition is exactly τ_f = (M/h)(q̇⁺ − b) ∈ −∂(μ|v| + ½F_v v²)(q̇⁺): the
// implicit law above, coupled through the full mass matrix.
//
// The solve. With A = M/h + diag(F_v) and g = (M/h) b the objective is
// ½ vᵀA v − gᵀv + Σ μ_i |v_i|. Given which joints stick (S) and the signs s of the others (F),
// its minimiser is the linear solve A_FF v_F = g_F − μ_F ∘ s_F, v_S = 0, and it is the
// minimiser when the pattern is consistent: sgn v_i = s_i on F and |(A v − g)_i| ≤ μ_i on S
// (KKT). The active-set solve (feature-sign search) starts from the previous step's pattern,
// which rarely changes between steps: then it is one Cholesky of at most n × n and one check.
// Otherwise it frees the stuck joint that most violates its condition, or line-searches to
// the best sign change, lowering the objective at every change; after max_pivots changes it
// falls back to cyclic coordinate descent (closed-form soft threshold per joint, a fixed
// sweep order). Both are deterministic; a joint whose minimiser is v_i = 0 sticks exactly.
#include <Eigen/Core>
#include <string>

namespace pulsevs::robot {

struct FrictionParams {
  double coulomb = 0.0;             // F_c, N·m (N for a prismatic joint)
  double breakaway = 0.0;           // F_s ≥ F_c, static (breakaway) level
  double viscous = 0.0;             // F_v, N·m·s/rad (N·s/m)
  double stribeck_velocity = 0.01;  // v_s > 0, rad/s (m/s)
  std::string Validate() const;
  // The magnitude F_c + (F_s − F_c) exp(−(v/v_s)²) at velocity v.
  double StribeckMagnitude(double v) const;
};

struct FrictionSolveOptions {
  bool active_set = true;    // false: coordinate descent only
  int max_pivots = 24;       // active-set pattern changes before coordinate descent takes over
  int max_sweeps = 100;      // coordinate descent
  double tolerance = 1e-13;  // on the largest velocity change of a sweep, relative to 1 + |v|
  std::string Validate() const;
};

struct FrictionSolution {
  bool exact = false;  // the active-set solve found the consistent pattern
  int pivots = 0;      // its pattern changes (0: the warm start's pattern held)
  int sweeps = 0;      // coordinate-descent sweeps (0 when the active set was exact)
  bool converged = false;
};

// Solves the step above. M: the n × n mass matrix (armature included); h: the step; qd: the
// start-of-step velocity; b: the end-of-step velocity without friction; scale multiplies
// every friction level (0 turns friction off). Writes q̇⁺ into v, the friction torque
// (M/h)(q̇⁺ − b) into tau_f and whether each joint sticks (q̇⁺_i = 0) into stuck. *v on
// entry, when it has n entries, is the warm start (the previous step's q̇⁺: its pattern of
// stuck joints and signs starts the active set, its values the sweeps; the problem is
// strictly convex, so the solution does not depend on it, only the work); otherwise both
// start from b.
FrictionSolution SolveFrictionStep(const Eigen::MatrixXd& M, double h, const Eigen::VectorXd& qd,
                                   const Eigen::VectorXd& b, const FrictionParams* params,
                                   double scale, const FrictionSolveOptions& options,
                                   Eigen::VectorXd* v, Eigen::VectorXd* tau_f,
                                   Eigen::Array<bool, Eigen::Dynamic, 1>* stuck);

}  // namespace pulsevs::robot
