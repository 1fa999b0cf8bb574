#pragma once
// Rigid transforms on SE(3) for pulsevs.
//
// Frames follow Drake's monogram notation: X_AB is the pose of frame B in frame A, so that
// p_A = X_AB * p_B, X_AC = X_AB * X_BC and X_BA = X_AB.inverse(). Units: metres, radians.
//
// Rotations are exchanged as θu, the rotation vector (angle θ ∈ [0, π] times unit axis u).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>

namespace pulsevs {

using Vector6d = Eigen::Matrix<double, 6, 1>;

// [a]x, the cross-product matrix: Skew(a) * b = a × b.
Eigen::Matrix3d Skew(const Eigen::Vector3d& a);

// Rodrigues: R = I + sinθ/θ [θu]x + (1 − cosθ)/θ² [θu]x², with series near θ = 0.
Eigen::Matrix3d RotationFromThetaU(const Eigen::Vector3d& theta_u);

// Inverse of RotationFromThetaU, θ ∈ [0, π]. Robust over the whole range:
//  - near 0 it uses the antisymmetric part with θ/sinθ expanded in series;
//  - near π it reads the axis from the symmetric part (R + Rᵀ)/2 − cosθ I = (1 − cosθ) uuᵀ
//    and takes its sign from the antisymmetric part sinθ [u]x.
// Axis convention at θ = π (to within kThetaUPiTolerance, where sinθ is round-off and the
// two axes ±u describe the same rotation): u is chosen so that its component of largest
// magnitude is positive (the first such component on a tie). The result is therefore a
// deterministic function of R, independent of round-off in the antisymmetric part.
Eigen::Vector3d ThetaUFromRotation(const Eigen::Matrix3d& R);
inline constexpr double kThetaUPiTolerance = 1e-9;

// A rigid transform X_AB = (R_AB, p_AoBo_A).
class Pose {
 public:
  Pose() : R_(Eigen::Matrix3d::Identity()), p_(Eigen::Vector3d::Zero()) {}
  // R must be a rotation matrix (orthonormal, det +1, to 1e-9); throws InputError otherwise.
  Pose(const Eigen::Matrix3d& R, const Eigen::Vector3d& p);
  // For R that is a rotation by construction (a product of elementary rotations from
  // cos/sin pairs): not checked, for hot loops such as a kinematic chain.
  static Pose FromTrustedRotation(const Eigen::Matrix3d& R, const Eigen::Vector3d& p) {
    return Pose(R, p, 0);
  }
  // From a translation (m) and a rotation vector θu (rad).
  static Pose FromTranslationThetaU(const Eigen::Vector3d& p, const Eigen::Vector3d& theta_u);
  static Pose Identity() { return Pose(); }
  // The bounds on a pose a user types as t (m) and θu (rad): finite, |t| <= 1e3 m and
  // |θu| <= 2π rad (beyond 2π the same rotation has a shorter vector; at 1e300 rad, θ²
  // overflows and sin θ keeps no digit). "" if accepted, else the problem with the values.
  static std::string TranslationThetaUProblem(const Eigen::Vector3d& p,
                                              const Eigen::Vector3d& theta_u);

  // Closed-form exponential of a body twist ξ = (v, ω), expressed in the moving frame and
  // held constant for dt seconds: X_AB(t + dt) = X_AB(t) * Exp(v, ω, dt).
  //   R = exp([ωdt]x),   p = V (v dt),   V = I + (1 − cosθ)/θ² [ωdt]x + (θ − sinθ)/θ³ [ωdt]x²
  // with θ = |ω| dt and series expansions of the coefficients near θ = 0.
  static Pose Exp(const Eigen::Vector3d& v, const Eigen::Vector3d& w, double dt);

  // Inverse of Exp over one unit of time: returns (ρ, θu) with Exp(ρ, θu, 1) == *this.
  Vector6d Log() const;

  const Eigen::Matrix3d& rotation() const { return R_; }
  const Eigen::Vector3d& translation() const { return p_; }
  Eigen::Vector3d ThetaU() const { return ThetaUFromRotation(R_); }

  Pose operator*(const Pose& X_BC) const { return Pose(R_ * X_BC.R_, p_ + R_ * X_BC.p_, 0); }
  Eigen::Vector3d operator*(const Eigen::Vector3d& p_B) const { return R_ * p_B + p_; }
  Pose inverse() const {
    const Eigen::Matrix3d Rt = R_.transpose();
    return Pose(Rt, -(Rt * p_), 0);
  }

 private:
  // Unchecked constructor for results of operations on valid poses.
  Pose(const Eigen::Matrix3d& R, const Eigen::Vector3d& p, int) : R_(R), p_(p) {}
  Eigen::Matrix3d R_;
  Eigen::Vector3d p_;
};

}  // namespace pulsevs
