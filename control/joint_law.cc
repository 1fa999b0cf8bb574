#include "control/joint_law.h"

#include <Eigen/Eigenvalues>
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

namespace {

// (G + λ²I)⁻¹ y through the eigen-decomposition of the Gram matrix G, λ from the smallest
// singular value (sets r's sigma_min, lambda, damped). Directions with nothing left
// (σ² + λ² at round-off level) are dropped, as a pseudo-inverse does.
template <typename Gram, typename Vec>
Vec DampedInverseTimes(const Gram& G, const Vec& y, const JointLawOptions& options,
                       JointLawResult* r) {
  Eigen::SelfAdjointEigenSolver<Gram> eig(G);
  PULSEVS_CHECK(eig.info() == Eigen::Success);
  const auto s2 = eig.eigenvalues().cwiseMax(0.0).eval();  // ascending
  r->sigma_min = std::sqrt(s2[0]);
  double lambda2 = 0.0;
  if (r->sigma_min < options.singular_threshold && options.damping > 0.0) {
    const double ratio = r->sigma_min / options.singular_threshold;
    lambda2 = options.damping * options.damping * (1.0 - ratio * ratio);
    r->damped = lambda2 > 0.0;
    r->lambda = std::sqrt(lambda2);
  }
  const double floor = 1e-14 * std::max(1.0, s2[s2.size() - 1]);
  auto inv = s2;
  for (int i = 0; i < s2.size(); ++i) {
    const double d = s2[i] + lambda2;
    inv[i] = d > floor ? 1.0 / d : 0.0;
  }
  const auto& U = eig.eigenvectors();
  return U * (inv.asDiagonal() * (U.transpose() * y));
}

}  // namespace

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

JointLawResult JointVelocities(const Vector6d& xi_C, const Pose& X_EC,
                               const Eigen::Matrix<double, 6, Eigen::Dynamic>& J_E,
                               const JointLawOptions& options) {
  const std::string problem = options.Validate();
  if (!problem.empty()) throw InputError(problem);
  const int n = static_cast<int>(J_E.cols());
  PULSEVS_CHECK(n >= 1);
  if (options.max_speed.size() != 0 && options.max_speed.size() != n) {
    throw InputError("joint law: max_speed has " + std::to_string(options.max_speed.size()) +
                     " entries for " + std::to_string(n) + " joints");
  }
  const Eigen::Matrix<double, 6, Eigen::Dynamic> A = TwistTransformCE(X_EC) * J_E;
  JointLawResult r;
  // The Gram matrix of the smaller side (its eigenvalues are the σ_i²): A Aᵀ, always 6 × 6,
  // when n ≥ 6; AᵀA otherwise.
  if (n >= 6) {
    const Eigen::Matrix<double, 6, 6> G = A * A.transpose();
    r.qd = A.transpose() * DampedInverseTimes(G, xi_C, options, &r);
  } else {
    const Eigen::MatrixXd G = A.transpose() * A;
    r.qd = DampedInverseTimes(G, Eigen::VectorXd(A.transpose() * xi_C), options, &r);
  }
  if (options.max_speed.size() == n) {
    double scale = 1.0;
    for (int i = 0; i < n; ++i) {
      const double a = std::abs(r.qd[i]);
      if (a > options.max_speed[i]) scale = std::min(scale, options.max_speed[i] / a);
    }
    if (scale < 1.0) {
      r.qd *= scale;
      r.saturated = true;
      r.scale = scale;
    }
  }
  return r;
}

}  // namespace pulsevs::control
