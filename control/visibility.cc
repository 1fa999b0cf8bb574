#include "control/visibility.h"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "core/error.h"

namespace pulsevs::control {

std::string VisibilityOptions::Validate() const {
  std::ostringstream os;
  os.precision(17);
  if (!(std::isfinite(margin_px) && margin_px >= 0.0 && margin_px <= 1000.0)) {
    os << "visibility_margin_px must be in [0, 1000] px, got " << margin_px;
  } else if (!(std::isfinite(zone_px) && zone_px > 0.0 && zone_px <= 1000.0)) {
    os << "visibility_zone_px must be in (0, 1000] px, got " << zone_px;
  } else if (!(std::isfinite(rate) && rate > 0.0 && rate <= 1e4)) {
    os << "visibility_rate must be in (0, 1e4] 1/s, got " << rate;
  }
  return os.str();
}

std::string VisibilityOptions::ValidateFor(const PinholeCamera& cam, double tbar,
                                           std::string* key) const {
  std::ostringstream os;
  os.precision(17);
  if (!(2.0 * margin_px < std::min(cam.width, cam.height))) {
    if (key) *key = "visibility_margin_px";
    os << "visibility_margin_px " << margin_px << " px leaves no window in the " << cam.width
       << " x " << cam.height << " image: expected less than half its smaller side";
  } else if (!(rate * tbar <= 1.0 + 1e-12)) {
    if (key) *key = "visibility_rate";
    os << "visibility_rate " << rate << " 1/s with tbar " << tbar
       << " s: expected at most 1/tbar (the barrier holds over one held period)";
  }
  return os.str();
}

ImageWindow ImageWindow::Of(const PinholeCamera& cam, double margin_px) {
  const Eigen::Vector2d lo = cam.ToNormalized({-0.5 + margin_px, -0.5 + margin_px});
  const Eigen::Vector2d hi =
      cam.ToNormalized({cam.width - 0.5 - margin_px, cam.height - 0.5 - margin_px});
  return {lo.x(), hi.x(), lo.y(), hi.y()};
}

double ImageWindow::Clearance(const Eigen::Vector2d& s) const {
  return std::min({s.x() - x_min, x_max - s.x(), s.y() - y_min, y_max - s.y()});
}

double BorderDistancePx(const PinholeCamera& cam, const Eigen::Vector2d& uv) {
  return std::min(
      {uv.x() + 0.5, cam.width - 0.5 - uv.x(), uv.y() + 0.5, cam.height - 0.5 - uv.y()});
}

Eigen::Matrix3d ThetaURate(const Eigen::Vector3d& tu) {
  const double th = tu.norm();
  if (th < 1e-12) return Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d K = Skew(tu / th);
  const auto sinc = [](double a) { return std::abs(a) < 1e-12 ? 1.0 : std::sin(a) / a; };
  const double s2 = sinc(0.5 * th);
  return Eigen::Matrix3d::Identity() + 0.5 * th * K + (1.0 - sinc(th) / (s2 * s2)) * K * K;
}

double FeatureBorderDistancePx(const PinholeCamera& cam, const Eigen::Vector3d& p, double r_m) {
  if (!(p.z() > 0.0)) return kBehindCameraPx;
  const double d = BorderDistancePx(cam, cam.ToPixel({p.x() / p.z(), p.y() / p.z()}));
  return std::max(kBehindCameraPx, d - r_m * std::max(cam.fx, cam.fy) / p.z());
}

namespace {

// The equality-constrained projection onto the rows `active` of A z = b (exact), its
// multipliers in *mu. False if their Gram matrix is singular.
bool ProjectOnActive(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const Eigen::VectorXd& z0,
                     const std::vector<int>& active, Eigen::VectorXd* z, Eigen::VectorXd* mu) {
  const int k = static_cast<int>(active.size());
  Eigen::MatrixXd As(k, A.cols());
  Eigen::VectorXd bs(k);
  for (int i = 0; i < k; ++i) {
    As.row(i) = A.row(active[i]);
    bs(i) = b(active[i]);
  }
  const Eigen::MatrixXd G = As * As.transpose();
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(G);
  if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-12)) return false;
  *mu = ldlt.solve(bs - As * z0);
  *z = z0 + As.transpose() * *mu;
  return mu->allFinite();
}

double MaxViolation(const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const Eigen::VectorXd& z) {
  return A.rows() == 0 ? 0.0 : std::max(0.0, (b - A * z).maxCoeff());
}

// The projection onto the constraints whose multiplier is positive, if it satisfies KKT
// (feasible within tol, multipliers ≥ 0): then it is the optimum, set in *z.
bool PolishOnActiveSet(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                       const Eigen::VectorXd& z0, const Eigen::VectorXd& mu, double tol,
                       Eigen::VectorXd* z) {
  std::vector<int> active;
  const double mu_tol = 1e-12 * (1.0 + mu.cwiseAbs().maxCoeff());
  for (int i = 0; i < A.rows(); ++i) {
    if (mu(i) > mu_tol) active.push_back(i);
  }
  if (active.empty()) return false;
  Eigen::VectorXd zp, mp;
  if (!ProjectOnActive(A, b, z0, active, &zp, &mp) || mp.minCoeff() < -mu_tol ||
      MaxViolation(A, b, zp) > tol) {
    return false;
  }
  *z = zp;
  return true;
}

}  // namespace

bool ProjectOntoPolyhedron(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                           const Eigen::VectorXd& z0, Eigen::VectorXd* z) {
  PULSEVS_CHECK(A.rows() == b.size() && A.cols() == z0.size());
  *z = z0;
  const double scale = 1.0 + z0.norm() + (b.size() ? b.cwiseAbs().maxCoeff() : 0.0);
  const double tol = 1e-12 * scale;
  if (MaxViolation(A, b, z0) <= tol) return true;
  // Hildreth: coordinate ascent on the dual, z = z0 + Aᵀμ, μ ≥ 0. Every few sweeps, the
  // constraints with μ > 0 are tried as the active set: the equality-constrained projection
  // onto them is the optimum when it is feasible with non-negative multipliers (KKT).
  Eigen::VectorXd mu = Eigen::VectorXd::Zero(A.rows());
  const Eigen::VectorXd norms = A.rowwise().squaredNorm();
  for (int sweep = 1; sweep <= 3000; ++sweep) {
    for (int i = 0; i < A.rows(); ++i) {
      if (!(norms(i) > 0.0)) continue;
      const double step = std::max(-mu(i), (b(i) - A.row(i).dot(*z)) / norms(i));
      mu(i) += step;
      *z += step * A.row(i).transpose();
    }
    if (sweep % 5 == 0 && PolishOnActiveSet(A, b, z0, mu, tol, z)) return true;
  }
  return MaxViolation(A, b, *z) <= 1e-9 * scale;
}

// The features seen from one pose: image point, depth, interaction matrix, image radius ρ
// and its rate row (dρ/dt = rho_rate ξ) of each.
struct VisibilityGuard::Seen {
  std::vector<Eigen::Vector2d> s;
  std::vector<double> Z, rho;
  std::vector<Eigen::Matrix<double, 2, 6>> L;
  std::vector<Eigen::Matrix<double, 1, 6>> rho_rate;
  double mean_depth = 0.0;
  bool all_in_front = true;

  Seen(const Pose& X_CsC, const std::vector<Eigen::Vector3d>& points_Cs,
       const std::vector<double>& radii_m) {
    const Eigen::Matrix3d Rt = X_CsC.rotation().transpose();
    for (std::size_t j = 0; j < points_Cs.size(); ++j) {
      const Eigen::Vector3d p = Rt * (points_Cs[j] - X_CsC.translation());
      if (!(p.z() > 0.0)) all_in_front = false;
      const double z = p.z(), x = p.x() / z, y = p.y() / z, r = radii_m[j];
      Eigen::Matrix<double, 2, 6> l;
      l << -1.0 / z, 0.0, x / z, x * y, -(1.0 + x * x), y,  //
          0.0, -1.0 / z, y / z, 1.0 + y * y, -x * y, -x;
      Eigen::Matrix<double, 1, 6> z_rate;  // Ż = −v_z − Z (ω_x y − ω_y x)
      z_rate << 0.0, 0.0, -1.0, -z * y, z * x, 0.0;
      s.emplace_back(x, y);
      Z.push_back(z);
      rho.push_back(r / z);
      rho_rate.push_back(-r / (z * z) * z_rate);
      L.push_back(l);
      mean_depth += z / static_cast<double>(points_Cs.size());
    }
  }
};

VisibilityGuard::VisibilityGuard(const VisibilityOptions& o, const PinholeCamera& camera,
                                 std::vector<Eigen::Vector3d> points_Cs,
                                 std::vector<double> radii_m, double lambda)
    : o_(o),
      window_(ImageWindow::Of(camera, o.margin_px)),
      zone_(o.zone_px / std::max(camera.fx, camera.fy)),
      points_Cs_(std::move(points_Cs)),
      radii_m_(std::move(radii_m)),
      lambda_(lambda) {
  PULSEVS_CHECK(!points_Cs_.empty() && lambda > 0.0);
  if (radii_m_.empty()) radii_m_.assign(points_Cs_.size(), 0.0);
  PULSEVS_CHECK(radii_m_.size() == points_Cs_.size());
  centroid_goal_.setZero();
  for (const Eigen::Vector3d& P : points_Cs_) {
    s_goal_.emplace_back(P.x() / P.z(), P.y() / P.z());
    centroid_goal_ += s_goal_.back() / static_cast<double>(points_Cs_.size());
  }
}

VisibilityGuard::Outcome VisibilityGuard::Constrain(const Pose& X_CsC, const UnitCommand& u,
                                                    double gv, double gw) {
  PULSEVS_CHECK(gv > 0.0 && gw > 0.0);
  switch (o_.strategy) {
    case Visibility::kNone:
      return {u, false, false};
    case Visibility::kSwitched:
      return Switched(X_CsC, u, gv, gw);
    case Visibility::kHybrid:
      return Hybrid(X_CsC, u, gv, gw);
    case Visibility::kBarrier:
      return Barrier(X_CsC, u, gv, gw);
  }
  return {u, false, false};
}

namespace {

using Vector6 = Eigen::Matrix<double, 6, 1>;

Vector6 MeanTwist(const UnitCommand& u, double gv, double gw) {
  Vector6 xi;
  xi << gv * u.v_hat, gw * u.w_hat;
  return xi;
}

UnitCommand UnitOf(const Vector6& xi, double gv, double gw) {
  return {xi.head<3>() / gv, xi.tail<3>() / gw};
}

// No twist meets every constraint: the penalised least squares of the constraints violated
// at z0, argmin ‖z − z0‖² + ρ Σ (a_i z − b_i)² (ρ = 1e4: near the constraints, not a jump).
Eigen::VectorXd Compromise(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                           const Eigen::VectorXd& z0) {
  constexpr double kRho = 1e4;
  Eigen::MatrixXd N = Eigen::MatrixXd::Identity(z0.size(), z0.size());
  Eigen::VectorXd rhs = z0;
  for (int i = 0; i < A.rows(); ++i) {
    if (A.row(i).dot(z0) >= b(i)) continue;
    N += kRho * A.row(i).transpose() * A.row(i);
    rhs += kRho * b(i) * A.row(i).transpose();
  }
  return N.ldlt().solve(rhs);
}

}  // namespace

double VisibilityGuard::PathClearance(const Pose& X_CsC, double gv, double gw) const {
  const Eigen::Vector3d t0 = X_CsC.translation(), tu0 = X_CsC.ThetaU();
  const double horizon = 5.0 / std::min(gv, gw);
  double least = std::numeric_limits<double>::infinity();
  for (int k = 0; k < kLookaheadSamples; ++k) {
    const double tau = horizon * k / (kLookaheadSamples - 1);
    const Eigen::Matrix3d Rt = RotationFromThetaU(tu0 * std::exp(-gw * tau)).transpose();
    const Eigen::Vector3d t = t0 * std::exp(-gv * tau);
    for (std::size_t j = 0; j < points_Cs_.size(); ++j) {
      const Eigen::Vector3d p = Rt * (points_Cs_[j] - t);
      if (!(p.z() > 0.0)) return -std::numeric_limits<double>::infinity();
      least =
          std::min(least, window_.Clearance({p.x() / p.z(), p.y() / p.z()}) - radii_m_[j] / p.z());
    }
  }
  return least;
}

VisibilityGuard::Outcome VisibilityGuard::Switched(const Pose& X_CsC, const UnitCommand& u,
                                                   double gv, double gw) {
  const double clear = PathClearance(X_CsC, gv, gw);
  guarding_ = guarding_ ? clear < 0.5 * zone_ : clear < 0.0;
  if (!guarding_) return {u, false, false};
  const Seen seen(X_CsC, points_Cs_, radii_m_);
  if (!seen.all_in_front) return {u, false, false};
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  Eigen::Matrix<double, 2, 6> L = Eigen::Matrix<double, 2, 6>::Zero();
  const double n = static_cast<double>(seen.s.size());
  for (std::size_t j = 0; j < seen.s.size(); ++j) {
    centroid += seen.s[j] / n;
    L += seen.L[j] / n;
  }
  Vector6 xi = MeanTwist(u, gv, gw);
  const Eigen::Matrix2d B = L.block<2, 2>(0, 3);
  if (!(std::abs(B.determinant()) > 1e-6)) return {u, false, false};
  const Eigen::Vector2d rhs =
      -lambda_ * (centroid - centroid_goal_) - L.leftCols<3>() * xi.head<3>() - L.col(5) * xi(5);
  const Eigen::Vector2d w_xy = B.lu().solve(rhs);
  UnitCommand out = u;  // translation and ω_z as commanded, bit for bit
  out.w_hat.head<2>() = w_xy / gw;
  return {out, true, false};
}

VisibilityGuard::Outcome VisibilityGuard::Hybrid(const Pose& X_CsC, const UnitCommand& u, double gv,
                                                 double gw) {
  const Seen seen(X_CsC, points_Cs_, radii_m_);
  std::vector<std::pair<int, double>> weighted;  // (row 2j + c, h)
  for (std::size_t j = 0; j < seen.s.size(); ++j) {
    for (int c = 0; c < 2; ++c) {
      const double v = seen.s[j](c);
      const double lo = c == 0 ? window_.x_min : window_.y_min;
      const double hi = c == 0 ? window_.x_max : window_.y_max;
      const double b = std::min(v - lo, hi - v) - seen.rho[j];
      if (b >= zone_ || !(seen.Z[j] > 0.0)) continue;  // safe, or behind: no image point
      const double h = b > 0.0 ? std::min((zone_ - b) / b, kMaxHybridWeight) : kMaxHybridWeight;
      weighted.emplace_back(static_cast<int>(2 * j) + c, h);
    }
  }
  if (weighted.empty()) return {u, false, false};
  const int m = 6 + static_cast<int>(weighted.size());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(m, 6);
  Eigen::VectorXd r(m);
  const double inv_z = 1.0 / std::max(seen.mean_depth, 1e-9);
  const Eigen::Vector3d tu = X_CsC.ThetaU();
  A.block<3, 3>(0, 0) = inv_z * X_CsC.rotation();
  A.block<3, 3>(3, 3) = ThetaURate(tu);
  r << -inv_z * gv * X_CsC.translation(), -gw * tu;
  for (std::size_t k = 0; k < weighted.size(); ++k) {
    const auto [row, h] = weighted[k];
    const int j = row / 2, c = row % 2;
    A.row(6 + k) = h * seen.L[j].row(c);
    r(6 + k) = -h * lambda_ * (seen.s[j](c) - s_goal_[j](c));
  }
  const Vector6 xi = A.colPivHouseholderQr().solve(r);
  if (!xi.allFinite()) return {u, false, false};
  return {UnitOf(xi, gv, gw), true, false};
}

VisibilityGuard::Outcome VisibilityGuard::Barrier(const Pose& X_CsC, const UnitCommand& u,
                                                  double gv, double gw) {
  const Seen seen(X_CsC, points_Cs_, radii_m_);
  const int n = static_cast<int>(seen.s.size());
  // z = D ξ with D = diag(I/Z̄, I): image-plane units for both channels.
  const double zbar = std::max(seen.mean_depth, 1e-9);
  Eigen::Matrix<double, 6, 1> d_inv;
  d_inv << zbar, zbar, zbar, 1.0, 1.0, 1.0;
  Eigen::MatrixXd A(4 * n, 6);
  Eigen::VectorXd b(4 * n);
  int rows = 0;
  for (int j = 0; j < n; ++j) {
    if (!(seen.Z[j] > 0.0)) continue;
    const double x = seen.s[j].x(), y = seen.s[j].y();
    const double dist[4] = {x - window_.x_min, window_.x_max - x, y - window_.y_min,
                            window_.y_max - y};
    for (int side = 0; side < 4; ++side) {
      const double sign = side % 2 == 0 ? 1.0 : -1.0;
      const Eigen::Matrix<double, 1, 6> rate = sign * seen.L[j].row(side / 2) - seen.rho_rate[j];
      A.row(rows) = rate.cwiseProduct(d_inv.transpose());
      b(rows) = -o_.rate * (dist[side] - seen.rho[j]);
      ++rows;
    }
  }
  const Vector6 xi0 = MeanTwist(u, gv, gw);
  const Eigen::VectorXd z0 = xi0.cwiseQuotient(d_inv);
  Eigen::VectorXd z;
  const bool feasible = ProjectOntoPolyhedron(A.topRows(rows), b.head(rows), z0, &z);
  if (!feasible || !z.allFinite()) z = Compromise(A.topRows(rows), b.head(rows), z0);
  const Vector6 xi = z.cwiseProduct(d_inv);
  const bool active = (xi - xi0).norm() > 1e-12 * (1.0 + xi0.norm());
  return {active ? UnitOf(xi, gv, gw) : u, active, !feasible};
}

}  // namespace pulsevs::control
