#include "control/joint_law.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace pulsevs::control {

std::string JointLawOptions::Validate() const {
  if (!(damping >= 0.0) || !std::isfinite(damping)) return "joint law: damping must be >= 0";
  if (!(singular_threshold >= 0.0) || !std::isfinite(singular_threshold)) {
    return "joint law: singular_threshold must be >= 0";
  }
  for (int i = 0; i < max_speed.size(); ++i) {
    if (!(max_speed[i] > 0.0)) return "joint law: max_speed must be > 0 for every joint";
  }
  return "";
}

Eigen::Matrix<double, 6, 6> TwistTransformCE(const Pose& X_EC) {
  const Pose X_CE = X_EC.inverse();
  const Eigen::Matrix3d& R = X_CE.rotation();
  Eigen::Matrix<double, 6, 6> V;
  V.topLeftCorner<3, 3>() = R;
  V.topRightCorner<3, 3>() = Skew(X_CE.translation()) * R;
  V.bottomLeftCorner<3, 3>().setZero();
  V.bottomRightCorner<3, 3>() = R;
  return V;
}

// (G + λ²I)⁻¹ through the eigen-decomposition of the Gram matrix G of the smaller side
// (A Aᵀ, always 6 × 6, when n ≥ 6; AᵀA otherwise: its eigenvalues are the σ_i²), λ from the
// smallest singular value. Directions with nothing left (σ² + λ² at round-off level) are
// dropped, as a pseudo-inverse does.
JointLawFactor::JointLawFactor(const Pose& X_EC,
                               const Eigen::Matrix<double, 6, Eigen::Dynamic>& J_E,
                               const JointLawOptions& options)
    : A_(TwistTransformCE(X_EC) * J_E), max_speed_(options.max_speed) {
  const std::string problem = options.Validate();
  if (!problem.empty()) throw InputError(problem);
  const int n = static_cast<int>(J_E.cols());
  PULSEVS_CHECK(n >= 1);
  if (options.max_speed.size() != 0 && options.max_speed.size() != n) {
    throw InputError("joint law: max_speed has " + std::to_string(options.max_speed.size()) +
                     " entries for " + std::to_string(n) + " joints");
  }
  Eigen::VectorXd s2;
  if (n >= 6) {
    const Eigen::Matrix<double, 6, 6> G = A_ * A_.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(G);
    PULSEVS_CHECK(eig.info() == Eigen::Success);
    s2 = eig.eigenvalues().cwiseMax(0.0);  // ascending
    U_ = eig.eigenvectors();
  } else {
    const Eigen::MatrixXd G = A_.transpose() * A_;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(G);
    PULSEVS_CHECK(eig.info() == Eigen::Success);
    s2 = eig.eigenvalues().cwiseMax(0.0);
    U_ = eig.eigenvectors();
  }
  sigma_min_ = std::sqrt(s2[0]);
  double lambda2 = 0.0;
  if (sigma_min_ < options.singular_threshold && options.damping > 0.0) {
    const double ratio = sigma_min_ / options.singular_threshold;
    lambda2 = options.damping * options.damping * (1.0 - ratio * ratio);
    damped_ = lambda2 > 0.0;
    lambda_ = std::sqrt(lambda2);
  }
  const double floor = 1e-14 * std::max(1.0, s2[s2.size() - 1]);
  inv_ = s2;
  for (int i = 0; i < s2.size(); ++i) {
    const double d = s2[i] + lambda2;
    inv_[i] = d > floor ? 1.0 / d : 0.0;
  }
}

JointLawResult JointLawFactor::Apply(const Vector6d& xi_C) const {
  JointLawResult r;
  r.sigma_min = sigma_min_;
  r.lambda = lambda_;
  r.damped = damped_;
  const int n = static_cast<int>(A_.cols());
  if (n >= 6) {
    r.qd = A_.transpose() * (U_ * (inv_.asDiagonal() * (U_.transpose() * xi_C)));
  } else {
    const Eigen::VectorXd y = A_.transpose() * xi_C;
    r.qd = U_ * (inv_.asDiagonal() * (U_.transpose() * y));
  }
  if (max_speed_.size() == n) {
    double scale = 1.0;
    for (int i = 0; i < n; ++i) {
      const double a = std::abs(r.qd[i]);
      if (a > max_speed_[i]) scale = std::min(scale, max_speed_[i] / a);
    }
    if (scale < 1.0) {
      r.qd *= scale;
      r.saturated = true;
      r.scale = scale;
    }
  }
  return r;
}

JointLawResult JointVelocities(const Vector6d& xi_C, const Pose& X_EC,
                               const Eigen::Matrix<double, 6, Eigen::Dynamic>& J_E,
                               const JointLawOptions& options) {
  return JointLawFactor(X_EC, J_E, options).Apply(xi_C);
}

}  // namespace pulsevs::control
