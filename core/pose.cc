#include "core/pose.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.h"

namespace pulsevs {
namespace {

// Coefficients of the SO(3)/SE(3) exponentials for angle θ:
//   a = sinθ/θ, b = (1 − cosθ)/θ², c = (θ − sinθ)/θ³.
struct ExpCoefficients {
  double a, b, c;
};

ExpCoefficients Coefficients(double theta2) {
  ExpCoefficients k;
  if (theta2 < 2.5e-3) {  // θ < 0.05: Taylor series, truncation < 1e-19.
    const double t2 = theta2, t4 = t2 * t2, t6 = t4 * t2, t8 = t4 * t4;
    k.a = 1.0 - t2 / 6.0 + t4 / 120.0 - t6 / 5040.0 + t8 / 362880.0;
    k.b = 0.5 - t2 / 24.0 + t4 / 720.0 - t6 / 40320.0 + t8 / 3628800.0;
    k.c = 1.0 / 6.0 - t2 / 120.0 + t4 / 5040.0 - t6 / 362880.0 + t8 / 39916800.0;
  } else {
    const double theta = std::sqrt(theta2);
    const double s = std::sin(theta), h = std::sin(0.5 * theta);
    k.a = s / theta;
    k.b = 2.0 * h * h / theta2;  // 1 − cosθ = 2 sin²(θ/2): no cancellation.
    k.c = (theta - s) / (theta2 * theta);
  }
  return k;
}

}  // namespace

Eigen::Matrix3d Skew(const Eigen::Vector3d& a) {
  Eigen::Matrix3d S;
  S << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return S;
}

Eigen::Matrix3d RotationFromThetaU(const Eigen::Vector3d& theta_u) {
  const ExpCoefficients k = Coefficients(theta_u.squaredNorm());
  const Eigen::Matrix3d K = Skew(theta_u);
  return Eigen::Matrix3d::Identity() + k.a * K + k.b * (K * K);
}

Eigen::Vector3d ThetaUFromRotation(const Eigen::Matrix3d& R) {
  const double c = std::clamp(0.5 * (R.trace() - 1.0), -1.0, 1.0);
  // w = vee((R − Rᵀ)/2) = sinθ u.
  const Eigen::Vector3d w(0.5 * (R(2, 1) - R(1, 2)), 0.5 * (R(0, 2) - R(2, 0)),
                          0.5 * (R(1, 0) - R(0, 1)));
  const double s = w.norm();
  const double theta = std::atan2(s, c);
  if (c > -0.5) {
    // θ < 120°: θu = θ/sinθ · w. θ/sinθ → 1 + θ²/6 as θ → 0.
    const double f = (s < 1e-6) ? 1.0 + s * s / 6.0 : theta / s;
    return f * w;
  }
  // Near π: (R + Rᵀ)/2 − c I = (1 − c) uuᵀ. Use the column with the largest diagonal; its
  // own component of u is then the largest in magnitude, and positive.
  Eigen::Matrix3d B = 0.5 * (R + R.transpose());
  B.diagonal().array() -= c;
  Eigen::Index i = 0;
  B.diagonal().maxCoeff(&i);
  Eigen::Vector3d u = B.col(i) / std::sqrt(B(i, i) * (1.0 - c));
  u.normalize();
  if (std::abs(M_PI - theta) > kThetaUPiTolerance && u.dot(w) < 0.0) u = -u;
  return theta * u;
}

Pose::Pose(const Eigen::Matrix3d& R, const Eigen::Vector3d& p) : R_(R), p_(p) {
  const double orth = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!R.allFinite() || !p.allFinite() || orth > 1e-9 || R.determinant() < 0.0) {
    std::ostringstream os;
    os << "Pose: rotation is not a finite rotation matrix (|RᵀR − I| = " << orth
       << ", det = " << R.determinant() << ") or translation is not finite";
    throw InputError(os.str());
  }
}

std::string Pose::TranslationThetaUProblem(const Eigen::Vector3d& p,
                                           const Eigen::Vector3d& theta_u) {
  std::ostringstream os;
  os.precision(15);  // the digits a user types
  if (!p.allFinite() || !(p.norm() <= 1e3)) {
    os << "translation [" << p.x() << ", " << p.y() << ", " << p.z()
       << "] m: expected finite with |t| <= 1000 m";
  } else if (!theta_u.allFinite() || !(theta_u.norm() <= 2.0 * M_PI)) {
    os << "rotation θu [" << theta_u.x() << ", " << theta_u.y() << ", " << theta_u.z()
       << "] rad: expected finite with |θu| <= 2π rad";
  }
  return os.str();
}

Pose Pose::FromTranslationThetaU(const Eigen::Vector3d& p, const Eigen::Vector3d& theta_u) {
  if (!p.allFinite() || !theta_u.allFinite()) {
    throw InputError("Pose: translation or θu is not finite");
  }
  return Pose(RotationFromThetaU(theta_u), p, 0);
}

Pose Pose::Exp(const Eigen::Vector3d& v, const Eigen::Vector3d& w, double dt) {
  const Eigen::Vector3d phi = w * dt;
  const Eigen::Vector3d rho = v * dt;
  const ExpCoefficients k = Coefficients(phi.squaredNorm());
  const Eigen::Matrix3d K = Skew(phi);
  const Eigen::Matrix3d K2 = K * K;
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity() + k.a * K + k.b * K2;
  const Eigen::Vector3d p = rho + k.b * phi.cross(rho) + k.c * phi.cross(phi.cross(rho));
  return Pose(R, p, 0);
}

Vector6d Pose::Log() const {
  const Eigen::Vector3d phi = ThetaUFromRotation(R_);
  const double t2 = phi.squaredNorm();
  // V⁻¹ = I − ½[φ]x + (1/θ²)(1 − a/(2b)) [φ]x², with a, b as in Coefficients.
  double g;
  if (t2 < 2.5e-3) {
    g = 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0;
  } else {
    const ExpCoefficients k = Coefficients(t2);
    g = (1.0 - k.a / (2.0 * k.b)) / t2;
  }
  const Eigen::Vector3d rho = p_ - 0.5 * phi.cross(p_) + g * phi.cross(phi.cross(p_));
  Vector6d out;
  out << rho, phi;
  return out;
}

}  // namespace pulsevs
