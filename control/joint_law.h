#pragma once
// The visual-servoing law on the joints (paper eq. 22), Eigen only.
//
// Eye-in-hand: E the flange, C the camera, X_EC the fixed mount. A flange twist
// ξ_E = (v_E, ω_E) expressed in E is seen in C as
//     ξ_C = ᶜV_e ξ_E,   ᶜV_e = [[R_CE, [p_CE]× R_CE], [0, R_CE]],
// with (R_CE, p_CE) the pose of E in C (X_CE = X_EC⁻¹), and ξ_E = ᵉJ_e(q) q̇. The joint
// velocities that realise the camera twist command ξ_C are
//     q̇ = (ᶜV_e ᵉJ_e)⁺ ξ_C = A⁺ ξ_C,   A = ᶜV_e ᵉJ_e (6 × n).
//
// Relation to eq. 22. The paper writes q̇ = −(L ᶜV_e ᵉJ_e)⁺ K e with L = diag(L_v, L_ω) the
// interaction matrix of the fully decoupled error e = (c*t_c, θu) and K = diag(g_v I₃, g_ω I₃)
// the modulated gains. The loop already forms the camera command ξ_C = −L⁻¹ K e = K (v̂, ω̂)
// (−L⁻¹ e = (v̂, ω̂), and K commutes with L⁻¹ because both are block-diagonal with the K
// blocks scalar multiples of I₃). When A is invertible,
//     (L A)⁺ K e = A⁻¹ L⁻¹ K e = A⁻¹ K L⁻¹ e,
// so −(L A)⁺ K e = A⁻¹ ξ_C: this function, fed the loop's ξ_C, is eq. 22. (For a
// non-square or singular A the two pseudo-inverses weigh the residual differently; this one
// minimises |A q̇ − ξ_C| in the camera twist, then |q̇|.)
//
// Near singularities: with σ_min the smallest singular value of A, the damped least-squares
// inverse A⁺_λ = Aᵀ (A Aᵀ + λ² I)⁻¹ (n ≥ 6; (AᵀA + λ²I)⁻¹Aᵀ for n < 6) is used with
//     λ² = λ_max² (1 − (σ_min/σ_threshold)²)   when σ_min < σ_threshold, else λ = 0
// (continuous in σ_min; Nakamura–Hanafusa / Chiaverini). Then the joint-speed limits: if
// some |q̇_i| > q̇_max,i the whole vector is scaled by s = min_i q̇_max,i/|q̇_i| (< 1), which
// keeps the direction of the motion (the camera twist is scaled, not distorted).
#include <Eigen/Core>
#include <string>

#include "core/pose.h"

namespace pulsevs::control {

struct JointLawOptions {
  double damping = 0.05;             // λ_max (units of A: m/rad and 1)
  double singular_threshold = 0.02;  // σ_threshold; 0 disables damping
  // q̇_max per joint (rad/s or m/s); empty: no saturation. Must match the joint count.
  Eigen::VectorXd max_speed;
  std::string Validate() const;
};

struct JointLawResult {
  Eigen::VectorXd qd;      // joint velocities (rad/s or m/s)
  double sigma_min = 0.0;  // smallest singular value of A = ᶜV_e ᵉJ_e
  double lambda = 0.0;     // damping used (0: plain pseudo-inverse)
  bool damped = false;
  bool saturated = false;
  double scale = 1.0;  // speed-limit scale applied (1: none)
};

// ᶜV_e from the mount X_EC.
Eigen::Matrix<double, 6, 6> TwistTransformCE(const Pose& X_EC);

// Eq. 22: q̇ for the camera twist command xi_C = (v, ω) in C. J_E is ᵉJ_e (6 × n, n ≥ 1).
// Throws InputError when the options are invalid or max_speed has the wrong size.
JointLawResult JointVelocities(const Vector6d& xi_C, const Pose& X_EC,
                               const Eigen::Matrix<double, 6, Eigen::Dynamic>& J_E,
                               const JointLawOptions& options);

// The same law with the decomposition of one ᵉJ_e kept: the pieces of a control tick share
// the tick's Jacobian (multirate refresh), so the eigen-decomposition of the Gram matrix is
// done once per refresh and each twist costs two small products. Apply(ξ) equals
// JointVelocities(ξ, X_EC, J_E, options) bit for bit.
class JointLawFactor {
 public:
  // Throws InputError as JointVelocities does.
  JointLawFactor(const Pose& X_EC, const Eigen::Matrix<double, 6, Eigen::Dynamic>& J_E,
                 const JointLawOptions& options);
  JointLawResult Apply(const Vector6d& xi_C) const;

 private:
  Eigen::Matrix<double, 6, Eigen::Dynamic> A_;
  Eigen::MatrixXd U_;    // eigenvectors of the Gram matrix
  Eigen::VectorXd inv_;  // 1 / (σ_i² + λ²), 0 where nothing is left
  Eigen::VectorXd max_speed_;
  double sigma_min_ = 0.0, lambda_ = 0.0;
  bool damped_ = false;
};

}  // namespace pulsevs::control
