#include "vision/pose_filter.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace pulsevs::vision {

std::string PoseFilterOptions::Validate() const {
  std::string key;
  const std::string p = settings::Problem(*this, &key);
  return p.empty() ? p : key + ": " + p;
}

Matrix6d Adjoint(const Pose& X) {
  Matrix6d A = Matrix6d::Zero();
  const Eigen::Matrix3d& R = X.rotation();
  A.topLeftCorner<3, 3>() = R;
  A.topRightCorner<3, 3>() = Skew(X.translation()) * R;
  A.bottomRightCorner<3, 3>() = R;
  return A;
}

Matrix6d CsCErrorJacobian(const Pose& X_CT) {
  Matrix6d A = Matrix6d::Identity();
  A.topRightCorner<3, 3>() = Skew(X_CT.translation());
  return A;
}

Matrix6d CsCCovarianceFromEstimate(const Pose& X_CT, const Matrix6d& cov_delta) {
  const Matrix6d A = CsCErrorJacobian(X_CT);
  const Matrix6d R = A * cov_delta * A.transpose();
  return 0.5 * (R + R.transpose());
}

Matrix6d ParentFrameCovariance(const Pose& X, const Matrix6d& P_body) {
  Matrix6d B = Matrix6d::Zero();
  B.topLeftCorner<3, 3>() = X.rotation();
  B.bottomRightCorner<3, 3>() = X.rotation();
  const Matrix6d P = B * P_body * B.transpose();
  return 0.5 * (P + P.transpose());
}

double Nees(const Pose& X_est, const Matrix6d& P, const Pose& X_true) {
  const Vector6d e = (X_est.inverse() * X_true).Log();
  const Eigen::LDLT<Matrix6d> ldlt(P);
  if (ldlt.info() != Eigen::Success) return std::numeric_limits<double>::quiet_NaN();
  return e.dot(ldlt.solve(e));
}

PoseFilter::PoseFilter(const PoseFilterOptions& options) : o_(options) {
  const std::string problem = o_.Validate();
  if (!problem.empty()) throw InputError("pose filter: " + problem);
  const double qv = o_.process_noise_v * o_.process_noise_v;
  const double qw = o_.process_noise_w * o_.process_noise_w;
  q_ << qv, qv, qv, qw, qw, qw;
}

void PoseFilter::Reset() {
  initialised_ = false;
  t_a_ = t_now_ = 0.0;
  X_a_ = X_now_ = Pose();
  P_a_.setZero();
  log_.clear();
  corrections_ = gated_ = too_old_ = reinitialised_ = gated_in_row_ = 0;
}

void PoseFilter::Predict(double t, const Pose& delta) {
  if (!(t > t_now_)) return;  // an empty piece moves nothing
  log_.push_back({t_now_, t, delta});
  t_now_ = t;
  if (initialised_) X_now_ = X_now_ * delta;
  if (log_.front().t1 < t_now_ - o_.history_s) Fold();
}

// The oldest piece out of the history: into the anchor (or forgotten, uninitialised).
void PoseFilter::Fold() {
  const Piece p = log_.front();
  if (initialised_) {
    const double t0 = std::max(p.t0, t_a_);
    const Pose d = MotionBetween(t0, p.t1);
    P_a_ = Propagated(P_a_, d, p.t1 - t0);
    X_a_ = X_a_ * d;
    t_a_ = p.t1;
  }
  log_.pop_front();
}

void PoseFilter::DropPiecesBefore(double t) {
  while (!log_.empty() && log_.front().t1 <= t) log_.pop_front();
}

Pose PoseFilter::MotionBetween(double t0, double t1) const {
  Pose m;
  for (const Piece& p : log_) {
    if (p.t1 <= t0) continue;
    if (p.t0 >= t1) break;
    const double a = std::max(p.t0, t0), b = std::min(p.t1, t1);
    if (a <= p.t0 && b >= p.t1) {
      m = m * p.delta;
    } else if (b > a) {  // a constant twist moves alike over any part of its length
      const Vector6d xi = p.delta.Log() * ((b - a) / (p.t1 - p.t0));
      m = m * Pose::Exp(xi.head<3>(), xi.tail<3>(), 1.0);
    }
  }
  return m;
}

Matrix6d PoseFilter::Propagated(const Matrix6d& P, const Pose& delta, double dt) const {
  const Matrix6d F = Adjoint(delta.inverse());
  Matrix6d out = F * P * F.transpose();
  out.diagonal() += q_ * dt;
  return 0.5 * (out + out.transpose());
}

Matrix6d PoseFilter::P() const {
  if (!initialised_) return Matrix6d::Zero();
  return Propagated(P_a_, MotionBetween(t_a_, t_now_), t_now_ - t_a_);
}

FilterStep PoseFilter::PriorAt(double t_c) const {
  FilterStep s;
  s.t = t_c;
  if (!initialised_ || t_c < t_a_) return s;
  t_c = std::min(t_c, t_now_);
  const Pose d = MotionBetween(t_a_, t_c);
  s.valid = true;
  s.X = X_a_ * d;
  s.P = Propagated(P_a_, d, t_c - t_a_);
  return s;
}

FilterStep PoseFilter::Initialise(double t_c, const Pose& Y, const Matrix6d& R) {
  initialised_ = true;
  gated_in_row_ = 0;
  t_a_ = t_c;
  X_a_ = Y;
  P_a_ = 0.5 * (R + R.transpose());
  X_now_ = X_a_ * MotionBetween(t_c, t_now_);
  DropPiecesBefore(t_c);
  return {FilterOutcome::kInitialised, true, t_c, X_a_, P_a_, 0.0};
}

FilterStep PoseFilter::Correct(double t_c, const Pose& Y, const Matrix6d& R) {
  t_c = std::min(t_c, t_now_);
  if (!initialised_) return Initialise(t_c, Y, R);
  FilterStep s = PriorAt(t_c);
  if (!s.valid) {
    ++too_old_;
    s.outcome = FilterOutcome::kTooOld;
    return s;
  }
  const Vector6d z = (s.X.inverse() * Y).Log();
  const Matrix6d S = s.P + R;
  const Eigen::LDLT<Matrix6d> ldlt(S);
  s.mahalanobis2 = z.dot(ldlt.solve(z));
  if (!(s.mahalanobis2 <= o_.gate_chi2)) {
    ++gated_;
    if (o_.reinit_after_gated > 0 && ++gated_in_row_ >= o_.reinit_after_gated) {
      ++reinitialised_;
      return Initialise(t_c, Y, R);
    }
    s.outcome = FilterOutcome::kGated;
    return s;
  }
  gated_in_row_ = 0;
  // K = P S⁻¹ (S and P symmetric): Kᵀ = S⁻¹ P.
  const Matrix6d K = ldlt.solve(s.P).transpose();
  const Vector6d dx = K * z;
  const Matrix6d I_K = Matrix6d::Identity() - K;
  const Matrix6d P = I_K * s.P * I_K.transpose() + K * R * K.transpose();
  s.X = s.X * Pose::Exp(dx.head<3>(), dx.tail<3>(), 1.0);
  s.P = 0.5 * (P + P.transpose());
  s.outcome = FilterOutcome::kCorrected;
  X_now_ = s.X * MotionBetween(t_c, t_now_);
  t_a_ = t_c;
  X_a_ = s.X;
  P_a_ = s.P;
  DropPiecesBefore(t_c);
  ++corrections_;
  return s;
}

}  // namespace pulsevs::vision
