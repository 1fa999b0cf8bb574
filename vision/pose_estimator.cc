#include "vision/pose_estimator.h"

#include <ceres/ceres.h>
#include <ceres/manifold.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <sstream>

#include "core/lens.h"

namespace pulsevs::vision {

double EllipseShapeMismatch(const Eigen::Matrix2d& S, const Eigen::Matrix2d& J) {
  const Eigen::Matrix2d P = J * J.transpose();
  const double ds = S.determinant(), dp = P.determinant();
  if (!(ds > 0.0) || !(S.trace() > 0.0) || !(dp > 0.0)) return 1e3;
  const Eigen::Matrix2d M = P.inverse() * S / std::sqrt(ds / dp);  // det M = 1
  const double t = 0.5 * M.trace();
  const double l = std::log(t + std::sqrt(std::max(0.0, t * t - 1.0)));  // λ = e^±l
  return 2.0 * l * l;
}

namespace {

constexpr double kMinDepth = 1e-6;         // m; points closer than this (or behind) are invalid
constexpr double kShapeSigmaFloor = 1e-3;  // log λ; see ShapeSigma

Eigen::Quaterniond QuaternionFromThetaU(const Eigen::Vector3d& w) {
  const double th = w.norm();
  const double h = 0.5 * th;
  // sin(θ/2)/θ with its series near 0.
  const double k = th < 1e-6 ? 0.5 - th * th / 48.0 : std::sin(h) / th;
  return Eigen::Quaterniond(std::cos(h), k * w.x(), k * w.y(), k * w.z());
}

// SE(3) with ambient coordinates x = (p (3), q (4, Eigen order x y z w)) and a 6-dim
// tangent δ = (δp, δθ): Plus(x, δ) = (p + δp, exp(δθ) ⊗ q). The cost functions below
// return their Jacobian directly in the tangent (first 6 columns, 7th column zero), so
// PlusJacobian is the lift [I₆; 0]: Ceres' product J_ambient · PlusJacobian then is the
// exact tangent Jacobian.
class SE3LeftManifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 7; }
  int TangentSize() const override { return 6; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    for (int i = 0; i < 3; ++i) x_plus_delta[i] = x[i] + delta[i];
    const Eigen::Map<const Eigen::Quaterniond> q(x + 3);
    Eigen::Map<Eigen::Quaterniond> out(x_plus_delta + 3);
    out = (QuaternionFromThetaU(Eigen::Vector3d(delta[3], delta[4], delta[5])) * q).normalized();
    return true;
  }
  bool PlusJacobian(const double* /*x*/, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> J(jacobian);
    J.setZero();
    J.topLeftCorner<6, 6>().setIdentity();
    return true;
  }
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    for (int i = 0; i < 3; ++i) y_minus_x[i] = y[i] - x[i];
    const Eigen::Map<const Eigen::Quaterniond> qy(y + 3), qx(x + 3);
    const Eigen::Vector3d w =
        ThetaUFromRotation((qy * qx.conjugate()).normalized().toRotationMatrix());
    for (int i = 0; i < 3; ++i) y_minus_x[3 + i] = w[i];
    return true;
  }
  bool MinusJacobian(const double* /*x*/, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jacobian);
    J.setZero();
    J.topLeftCorner<6, 6>().setIdentity();
    return true;
  }
};

// Whitened shape residual of one imaged disc: how the ellipse shape predicted at the pose
// (second moments ∝ J Jᵀ, J the plane-to-pixel Jacobian at the disc centre) differs from the
// measured one S, both at unit determinant: M = W (J Jᵀ)_n W with W = S_n^(−1/2), residual
// (M00 − 1, √2 M01, M11 − 1) / sigma (≈ the deviation of log λ, λ the eigenvalues of
// S_n⁻¹ (J Jᵀ)_n). Used where the points leave a direction of the pose unobserved.
// Jacobian in the tangent of SE3LeftManifold by central differences (6 directions).
class ShapeCostFunction final : public ceres::SizedCostFunction<3, 7> {
 public:
  Eigen::Vector2d p_T = Eigen::Vector2d::Zero();  // disc centre on the plane of T
  Eigen::Matrix2d W = Eigen::Matrix2d::Identity();
  double inv_sigma = 1.0;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();

  void SetMeasured(const Eigen::Matrix2d& S) {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(S / std::sqrt(S.determinant()));
    W = es.eigenvectors() * es.eigenvalues().cwiseInverse().cwiseSqrt().asDiagonal() *
        es.eigenvectors().transpose();
  }
  bool Residual(const Eigen::Matrix3d& R, const Eigen::Vector3d& t, double* r) const {
    const Eigen::Matrix3d H = PlaneToPixelHomography(K, R, t);
    if (!((H * Eigen::Vector3d(p_T.x(), p_T.y(), 1.0)).z() > kMinDepth)) return false;
    const Eigen::Matrix2d J = HomographyJacobian(H, p_T);
    const Eigen::Matrix2d P = J * J.transpose();
    const double d = P.determinant();
    if (!(d > 0.0)) return false;
    const Eigen::Matrix2d M = W * (P / std::sqrt(d)) * W;
    r[0] = (M(0, 0) - 1.0) * inv_sigma;
    r[1] = std::sqrt(2.0) * M(0, 1) * inv_sigma;
    r[2] = (M(1, 1) - 1.0) * inv_sigma;
    return true;
  }
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const double* x = parameters[0];
    const Eigen::Vector3d t(x[0], x[1], x[2]);
    const Eigen::Matrix3d R = Eigen::Map<const Eigen::Quaterniond>(x + 3).toRotationMatrix();
    if (!Residual(R, t, residuals)) return false;
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 3, 7, Eigen::RowMajor>> Jac(jacobians[0]);
      Jac.col(6).setZero();
      constexpr double h = 1e-6;
      for (int k = 0; k < 6; ++k) {
        double rp[3], rm[3];
        Eigen::Vector3d e = Eigen::Vector3d::Zero();
        e[k % 3] = h;
        const bool ok = k < 3
                            ? Residual(R, t + e, rp) && Residual(R, t - e, rm)
                            : Residual(QuaternionFromThetaU(e).toRotationMatrix() * R, t, rp) &&
                                  Residual(QuaternionFromThetaU(-e).toRotationMatrix() * R, t, rm);
        if (!ok) return false;
        for (int i = 0; i < 3; ++i) Jac(i, k) = (rp[i] - rm[i]) / (2.0 * h);
      }
    }
    return true;
  }
};

// Shape noise (in log λ) of a disc blob whose centre has σ sigma_px and whose equivalent
// radius is radius_px: 5 sigma_px / radius_px, floored for rendering and anti-aliasing
// error. Calibrated on the default scenario's image (noise σ 2, blur 0.5 px; discs of
// 12-16 px radius): the shape chi2 per degree of freedom at the estimate is 1.2.
double ShapeSigma(double sigma_px, double radius_px) {
  return std::max(kShapeSigmaFloor, 5.0 * sigma_px / std::max(radius_px, 1.0));
}

// The whitening of a pixel residual with covariance Σ: W = L⁻¹ (Σ = L Lᵀ), so that
// |W r|² = rᵀ Σ⁻¹ r. Zero where Σ is not positive definite.
Eigen::Matrix2d Whitening(const Eigen::Matrix2d& cov) {
  const Eigen::LLT<Eigen::Matrix2d> llt(cov);
  if (llt.info() != Eigen::Success) return Eigen::Matrix2d::Zero();
  return llt.matrixL().solve(Eigen::Matrix2d::Identity());
}

// Whitened pinhole reprojection residual of one point, analytic tangent Jacobian. With a full
// pixel covariance (full) the rows are whitened by W, else by the scalar inv_sigma.
class PointCost final : public ceres::SizedCostFunction<2, 7> {
 public:
  Eigen::Vector3d p_T = Eigen::Vector3d::Zero();
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  double inv_sigma = 1.0;
  bool full = false;
  Eigen::Matrix2d W = Eigen::Matrix2d::Identity();
  double fx = 1, fy = 1, cx = 0, cy = 0;

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const double* x = parameters[0];
    const Eigen::Map<const Eigen::Vector3d> p(x);
    const Eigen::Map<const Eigen::Quaterniond> q(x + 3);
    const Eigen::Vector3d a = q * p_T;
    const Eigen::Vector3d pc = a + p;
    if (!(pc.z() > kMinDepth)) return false;
    const double iz = 1.0 / pc.z();
    if (full) {
      const Eigen::Vector2d r =
          W * Eigen::Vector2d(fx * pc.x() * iz + cx - uv.x(), fy * pc.y() * iz + cy - uv.y());
      residuals[0] = r.x();
      residuals[1] = r.y();
    } else {
      residuals[0] = (fx * pc.x() * iz + cx - uv.x()) * inv_sigma;
      residuals[1] = (fy * pc.y() * iz + cy - uv.y()) * inv_sigma;
    }
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 2, 7, Eigen::RowMajor>> J(jacobians[0]);
      Eigen::Matrix<double, 2, 3> d;
      d << fx * iz, 0.0, -fx * pc.x() * iz * iz, 0.0, fy * iz, -fy * pc.y() * iz * iz;
      if (full) {
        d = (W * d).eval();
      } else {
        d *= inv_sigma;
      }
      J.leftCols<3>() = d;
      J.block<2, 3>(0, 3) = -d * Skew(a);
      J.col(6).setZero();
    }
    return true;
  }
};

struct Candidate {
  Pose X;
  double chi2 = 0.0;
  int iterations = 0;
};

// The solutions being compared, at most two.
struct CandidatePair {
  Candidate c[2];
  int n = 0;
};

// Lower chi2 first.
void RankByChi2(CandidatePair* cand) {
  if (cand->n == 2 && cand->c[1].chi2 < cand->c[0].chi2) std::swap(cand->c[0], cand->c[1]);
}

// Starts converge to the same solutions several times: keep the best two different ones.
void KeepDistinct(const Candidate& c, CandidatePair* cand) {
  Candidate* same = nullptr;
  for (int k = 0; k < cand->n; ++k) {
    if (RotationDistance(cand->c[k].X, c.X) < 1e-4 &&
        (cand->c[k].X.translation() - c.X.translation()).norm() < 1e-6) {
      same = &cand->c[k];
    }
  }
  if (same != nullptr) {
    if (c.chi2 < same->chi2) *same = c;
  } else if (cand->n < 2) {
    cand->c[cand->n++] = c;
  } else {
    Candidate& worst = cand->c[0].chi2 > cand->c[1].chi2 ? cand->c[0] : cand->c[1];
    if (c.chi2 < worst.chi2) worst = c;
  }
}

bool AllFinite(const std::vector<Correspondence>& corr) {
  for (const auto& c : corr) {
    if (!c.p_T.allFinite() || !c.uv.allFinite() || !std::isfinite(c.sigma_px) ||
        !(c.sigma_px > 0.0)) {
      return false;
    }
    if (HasPixelCovariance(c) && (!c.cov_px.allFinite() || c.cov_px(0, 1) != c.cov_px(1, 0) ||
                                  Whitening(c.cov_px).isZero(0.0))) {
      return false;
    }
  }
  return true;
}

// Ratio of the smallest to the largest eigenvalue of the 2D scatter of `pts`.
double Flatness(const std::vector<Eigen::Vector2d>& pts) {
  Eigen::Vector2d m = Eigen::Vector2d::Zero();
  for (const auto& p : pts) m += p;
  m /= static_cast<double>(pts.size());
  Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
  for (const auto& p : pts) S += (p - m) * (p - m).transpose();
  const double tr = S.trace(), det = S.determinant();
  const double disc = std::sqrt(std::max(0.0, 0.25 * tr * tr - det));
  const double l1 = 0.5 * tr + disc, l2 = 0.5 * tr - disc;
  return l1 > 0.0 ? std::max(0.0, l2) / l1 : 0.0;
}

// IPPE (Collins & Bartoli, IJCV 2014, Algorithm 1) from the homography's Jacobian J at the
// plane origin and the image v of that origin (normalized coordinates). Two rotations.
void IppeRotations(const Eigen::Vector2d& v, const Eigen::Matrix2d& J, Eigen::Matrix3d* R1,
                   Eigen::Matrix3d* R2) {
  const double t = v.norm();
  Eigen::Matrix3d Rv = Eigen::Matrix3d::Identity();
  if (t > 1e-14) {
    const double s = std::sqrt(1.0 + t * t);
    const double ct = 1.0 / s, st = t / s;
    Eigen::Matrix3d k = Eigen::Matrix3d::Zero();
    k(0, 2) = v.x() / t;
    k(1, 2) = v.y() / t;
    k(2, 0) = -v.x() / t;
    k(2, 1) = -v.y() / t;
    Rv += st * k + (1.0 - ct) * k * k;
  }
  Eigen::Matrix<double, 2, 3> P;
  P << 1, 0, -v.x(), 0, 1, -v.y();
  const Eigen::Matrix2d B = (P * Rv).leftCols<2>();
  const Eigen::Matrix2d A = B.inverse() * J;
  // Largest singular value of the 2x2 A, in closed form.
  const double a2 = A.squaredNorm(), det = A.determinant();
  const double gamma = std::sqrt(0.5 * (a2 + std::sqrt(std::max(0.0, a2 * a2 - 4 * det * det))));
  const Eigen::Matrix2d R22 = A / gamma;
  const Eigen::Matrix2d rr = Eigen::Matrix2d::Identity() - R22.transpose() * R22;
  const Eigen::Vector2d b(std::sqrt(std::max(0.0, rr(0, 0))),
                          (rr(0, 1) < 0 ? -1.0 : 1.0) * std::sqrt(std::max(0.0, rr(1, 1))));
  Eigen::Matrix<double, 3, 2> M;
  M.topRows<2>() = R22;
  M.row(2) = b.transpose();
  const Eigen::Vector3d c = M.col(0).cross(M.col(1));
  Eigen::Matrix3d S1, S2;
  S1.leftCols<2>() = M;
  S1.col(2) = c;
  S2.leftCols<2>() = M;
  S2.row(2).head<2>() = -b.transpose();
  S2.col(2) = Eigen::Vector3d(-c.x(), -c.y(), c.z());
  *R1 = Rv * S1;
  *R2 = Rv * S2;
}

// Re-orthonormalises a nearly orthonormal matrix (nearest rotation, SVD).
bool NearestRotation(const Eigen::Matrix3d& M, Eigen::Matrix3d* R) {
  if (!M.allFinite()) return false;
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  *R = svd.matrixU() * D * svd.matrixV().transpose();
  return true;
}

double Cross2(const Eigen::Vector2d& u, const Eigen::Vector2d& v) {
  return u.x() * v.y() - u.y() * v.x();
}

// Whether q determines a homography, hence IPPE: 4 plane points of which no 3 are collinear
// (3 discs and a marker on the edge between two of them have none such).
bool HomographyDetermined(const std::vector<Eigen::Vector2d>& q) {
  const std::size_t n = q.size();
  if (n > 8) return true;  // the shipped grids; small sets are searched exhaustively
  double s2 = 0.0;
  for (const auto& a : q) {
    for (const auto& b : q) s2 = std::max(s2, (a - b).squaredNorm());
  }
  const auto apart = [&](std::size_t i, std::size_t j, std::size_t k) {
    return std::abs(Cross2(q[j] - q[i], q[k] - q[i])) > 1e-6 * s2;
  };
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = a + 1; b < n; ++b) {
      for (std::size_t c = b + 1; c < n; ++c) {
        if (!apart(a, b, c)) continue;
        for (std::size_t d = c + 1; d < n; ++d) {
          if (apart(a, b, d) && apart(a, c, d) && apart(b, c, d)) return true;
        }
      }
    }
  }
  return false;
}

// Starts where the points do not determine a homography: the up to 4 P3P solutions
// (OpenCV's AP3P) on the 3 points spanning the largest triangle, and SQPnP's on all; on
// normalized image coordinates, into *out.
void DegenerateStarts(const std::vector<Eigen::Vector2d>& q, const std::vector<Eigen::Vector2d>& x,
                      std::vector<Pose>* out) {
  out->clear();
  const std::size_t n = q.size();
  std::array<std::size_t, 3> tri{0, 1, 2};
  double best = -1.0;
  for (std::size_t a = 0; a < n; ++a) {
    for (std::size_t b = a + 1; b < n; ++b) {
      for (std::size_t c = b + 1; c < n; ++c) {
        const double area = std::abs(Cross2(q[b] - q[a], q[c] - q[a]));
        if (area > best) {
          best = area;
          tri = {a, b, c};
        }
      }
    }
  }
  const auto collect = [&](const std::vector<cv::Point3d>& obj, const std::vector<cv::Point2d>& img,
                           cv::SolvePnPMethod flag) {
    std::vector<cv::Mat> rs, ts;
    try {
      if (flag == cv::SOLVEPNP_AP3P) {  // all (up to 4) roots of the 3 points
        cv::solveP3P(obj, img, cv::Matx33d::eye(), cv::noArray(), rs, ts, flag);
      } else {
        cv::solvePnPGeneric(obj, img, cv::Matx33d::eye(), cv::noArray(), rs, ts, false, flag);
      }
    } catch (const cv::Exception&) {
      return;
    }
    for (std::size_t k = 0; k < rs.size(); ++k) {
      const Eigen::Vector3d w(rs[k].at<double>(0), rs[k].at<double>(1), rs[k].at<double>(2));
      const Eigen::Vector3d p(ts[k].at<double>(0), ts[k].at<double>(1), ts[k].at<double>(2));
      if (w.allFinite() && p.allFinite()) out->push_back(Pose::FromTranslationThetaU(p, w));
    }
  };
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (std::size_t i : tri) {
    obj.emplace_back(q[i].x(), q[i].y(), 0.0);
    img.emplace_back(x[i].x(), x[i].y());
  }
  collect(obj, img, cv::SOLVEPNP_AP3P);
  obj.clear();
  img.clear();
  for (std::size_t i = 0; i < n; ++i) {
    obj.emplace_back(q[i].x(), q[i].y(), 0.0);
    img.emplace_back(x[i].x(), x[i].y());
  }
  collect(obj, img, cv::SOLVEPNP_SQPNP);
}

// Undistorted pixels of distorted ones by OpenCV: cv::fisheye::undistortPoints for the
// equidistant model, cv::undistortPoints otherwise.
std::vector<cv::Point2d> UndistortWithOpenCv(const PinholeCamera& camera,
                                             const std::vector<cv::Point2d>& img) {
  const cv::Matx33d K(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  std::vector<cv::Point2d> und;
  if (camera.distortion_model == "equidistant") {
    cv::fisheye::undistortPoints(img, und, K, camera.distortion, cv::noArray(), K);
  } else {
    cv::undistortPoints(img, und, K, camera.distortion, cv::noArray(), K);
  }
  return und;
}

// Isotropic normalisation of both point sets: centroids and the inverse mean distances to
// them (mean distance -> 1).
struct IppeNormalization {
  Eigen::Vector2d cq = Eigen::Vector2d::Zero(), cx = Eigen::Vector2d::Zero();
  double sq = 0.0, sx = 0.0;
};

// False if either point set has no extent.
bool Normalize(const std::vector<Eigen::Vector2d>& q, const std::vector<Eigen::Vector2d>& x,
               IppeNormalization* nz) {
  const std::size_t n = q.size();
  for (std::size_t i = 0; i < n; ++i) {
    nz->cq += q[i];
    nz->cx += x[i];
  }
  nz->cq /= static_cast<double>(n);
  nz->cx /= static_cast<double>(n);
  for (std::size_t i = 0; i < n; ++i) {
    nz->sq += (q[i] - nz->cq).norm();
    nz->sx += (x[i] - nz->cx).norm();
  }
  if (!(nz->sq > 0.0) || !(nz->sx > 0.0)) return false;
  nz->sq = static_cast<double>(n) / nz->sq;  // mean distance -> 1
  nz->sx = static_cast<double>(n) / nz->sx;
  return true;
}

// The homography H (H(2, 2) = 1) from centred plane coordinates q − cq to normalized image
// coordinates: DLT with h33 = 1 on normalized data (the centred plane origin images to a
// finite point), then undone. False on degenerate data.
bool CentredHomography(const std::vector<Eigen::Vector2d>& q, const std::vector<Eigen::Vector2d>& x,
                       const IppeNormalization& nz, Eigen::Matrix3d* H) {
  Eigen::Matrix<double, 8, 8> AtA = Eigen::Matrix<double, 8, 8>::Zero();
  Eigen::Matrix<double, 8, 1> Atb = Eigen::Matrix<double, 8, 1>::Zero();
  for (std::size_t i = 0; i < q.size(); ++i) {
    const Eigen::Vector2d a = nz.sq * (q[i] - nz.cq), m = nz.sx * (x[i] - nz.cx);
    Eigen::Matrix<double, 8, 1> r1, r2;
    r1 << a.x(), a.y(), 1, 0, 0, 0, -m.x() * a.x(), -m.x() * a.y();
    r2 << 0, 0, 0, a.x(), a.y(), 1, -m.y() * a.x(), -m.y() * a.y();
    AtA.noalias() += r1 * r1.transpose() + r2 * r2.transpose();
    Atb += r1 * m.x() + r2 * m.y();
  }
  Eigen::LDLT<Eigen::Matrix<double, 8, 8>> ldlt(AtA);
  if (ldlt.info() != Eigen::Success) return false;
  const Eigen::Matrix<double, 8, 1> h = ldlt.solve(Atb);
  if (!h.allFinite()) return false;
  Eigen::Matrix3d Hn;
  Hn << h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], 1.0;
  Eigen::Matrix3d Tx = Eigen::Matrix3d::Identity(), Sq = Eigen::Matrix3d::Identity();
  Tx(0, 0) = Tx(1, 1) = 1.0 / nz.sx;
  Tx(0, 2) = nz.cx.x();
  Tx(1, 2) = nz.cx.y();
  Sq(0, 0) = Sq(1, 1) = nz.sq;
  *H = Tx * Hn * Sq;
  if (!(std::abs((*H)(2, 2)) > 1e-300)) return false;
  *H /= (*H)(2, 2);
  return true;
}

// Least-squares translation for fixed R (algebraic error), on the original points; false if
// it is not finite.
bool IppeTranslation(const Eigen::Matrix3d& R, const std::vector<Eigen::Vector2d>& q,
                     const std::vector<Eigen::Vector2d>& x, Eigen::Vector3d* t) {
  Eigen::Matrix3d AtA3 = Eigen::Matrix3d::Zero();
  Eigen::Vector3d Atb3 = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < q.size(); ++i) {
    const Eigen::Vector3d a = R.leftCols<2>() * q[i];
    const Eigen::Vector3d r1(1, 0, -x[i].x()), r2(0, 1, -x[i].y());
    AtA3.noalias() += r1 * r1.transpose() + r2 * r2.transpose();
    Atb3 += r1 * (x[i].x() * a.z() - a.x()) + r2 * (x[i].y() * a.z() - a.y());
  }
  *t = AtA3.ldlt().solve(Atb3);
  return t->allFinite();
}

// Homography-based IPPE on target points `q` (in-plane, any centre) and normalized image
// points `x`. Returns the number of solutions (0 on degenerate data), X_CT for each.
int Ippe(const std::vector<Eigen::Vector2d>& q, const std::vector<Eigen::Vector2d>& x,
         Pose out[2]) {
  IppeNormalization nz;
  if (!Normalize(q, x, &nz)) return 0;
  Eigen::Matrix3d H;
  if (!CentredHomography(q, x, nz, &H)) return 0;
  const Eigen::Vector2d v(H(0, 2), H(1, 2));
  Eigen::Matrix2d J;
  J << H(0, 0) - H(2, 0) * H(0, 2), H(0, 1) - H(2, 1) * H(0, 2), H(1, 0) - H(2, 0) * H(1, 2),
      H(1, 1) - H(2, 1) * H(1, 2);
  if (!J.allFinite() || std::abs(J.determinant()) < 1e-300) return 0;
  Eigen::Matrix3d Rs[2];
  IppeRotations(v, J, &Rs[0], &Rs[1]);
  int k = 0;
  for (const auto& Rraw : Rs) {
    Eigen::Matrix3d R;
    if (!NearestRotation(Rraw, &R)) continue;
    Eigen::Vector3d t;
    if (!IppeTranslation(R, q, x, &t)) continue;
    out[k++] = Pose(R, t);
  }
  return k;
}

}  // namespace

std::string PoseEstimatorOptions::Validate() const {
  std::ostringstream os;
  if (max_iterations < 1) {
    os << "max_iterations must be >= 1, got " << max_iterations;
  } else if (!(loss_scale > 0.0) || !std::isfinite(loss_scale)) {
    os << "loss_scale must be finite and > 0, got " << loss_scale;
  } else if (!(ambiguity_chi2_gap >= 0.0) || !std::isfinite(ambiguity_chi2_gap)) {
    os << "ambiguity_chi2_gap must be finite and >= 0, got " << ambiguity_chi2_gap;
  } else if (!(prior_gate_deg > 0.0) || !std::isfinite(prior_gate_deg)) {
    os << "prior_gate_deg must be finite and > 0, got " << prior_gate_deg;
  } else if (!std::isfinite(second_candidate_chi2_factor)) {
    os << "second_candidate_chi2_factor must be finite";
  }
  return os.str();
}

Eigen::MatrixXd ProjectionJacobian(const std::vector<Eigen::Vector3d>& p_T,
                                   const PinholeCamera& camera, const Pose& X_CT) {
  Eigen::MatrixXd J(2 * p_T.size(), 6);
  for (std::size_t i = 0; i < p_T.size(); ++i) {
    const Eigen::Vector3d a = X_CT.rotation() * p_T[i];
    const Eigen::Vector3d pc = a + X_CT.translation();
    const double iz = 1.0 / pc.z();
    Eigen::Matrix<double, 2, 3> d;
    d << camera.fx * iz, 0.0, -camera.fx * pc.x() * iz * iz, 0.0, camera.fy * iz,
        -camera.fy * pc.y() * iz * iz;
    J.block<2, 3>(2 * i, 0) = d;
    J.block<2, 3>(2 * i, 3) = -d * Skew(a);
  }
  return J;
}

bool CramerRaoCovariance(const std::vector<Eigen::Vector3d>& p_T, const PinholeCamera& camera,
                         const Pose& X_CT, double sigma_px, Matrix6d* cov) {
  const Eigen::MatrixXd J = ProjectionJacobian(p_T, camera, X_CT);
  const Matrix6d info = J.transpose() * J;
  Eigen::FullPivLU<Matrix6d> lu(info);
  if (!lu.isInvertible()) return false;
  *cov = sigma_px * sigma_px * lu.inverse();
  return true;
}

Vector6d PoseError(const Pose& X_CT_est, const Pose& X_CT_true) {
  Vector6d e;
  e.head<3>() = X_CT_est.translation() - X_CT_true.translation();
  e.tail<3>() = ThetaUFromRotation(X_CT_est.rotation() * X_CT_true.rotation().transpose());
  return e;
}

double RotationDistance(const Pose& a, const Pose& b) {
  return ThetaUFromRotation(a.rotation() * b.rotation().transpose()).norm();
}

struct PoseEstimator::Impl {
  PoseEstimatorOptions options;
  std::string options_problem;  // options.Validate(), once: the options do not change
  PinholeCamera camera_ok;      // the last camera that passed Validate()
  bool camera_valid = false;
  SE3LeftManifold manifold;
  std::vector<std::unique_ptr<PointCost>> costs;
  // Disc-shape residuals, the first nshape in use (point sets without a homography).
  std::vector<std::unique_ptr<ShapeCostFunction>> shape_costs;
  std::size_t nshape = 0;
  std::unique_ptr<ceres::LossFunction> loss;
  ceres::Problem::Options problem_options;
  ceres::Solver::Options solver_options;
  // Scratch.
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  std::vector<Eigen::Vector2d> ideal;  // undistorted pixels
  std::vector<Eigen::Vector2d> flat;
  std::vector<Eigen::Vector2d> qs;
  std::vector<Pose> starts;            // starts for point sets without a homography
  const Pose* forced_start = nullptr;  // RefineFrom: this start instead of IPPE

  double Chi2(const std::vector<Correspondence>& corr, const Pose& X, double* sum_sq_px) const;
  bool Refine(std::size_t n, Candidate* c);
  bool CheckInputs(const std::vector<Correspondence>& corr, const PinholeCamera& camera,
                   PoseEstimate* out);
  void SetUpPointCosts(const std::vector<Correspondence>& corr, const PinholeCamera& camera);
  void SetUpShapeCosts(const std::vector<Correspondence>& corr, const PinholeCamera& camera);
  CandidatePair StartCandidates(const std::vector<Correspondence>& corr, bool degenerate);
  CandidatePair DegenerateCandidates(const std::vector<Correspondence>& corr);
  void RefineCandidates(const std::vector<Correspondence>& corr, const PinholeCamera& camera,
                        const Pose* prior, bool also_start_from_prior, int dof,
                        CandidatePair* cand);
  void RefineKeepingStart(const std::vector<Correspondence>& corr, Candidate* c);
  void RefineSecond(const std::vector<Correspondence>& corr, const PinholeCamera& camera,
                    CandidatePair* cand);
  bool RefineFromPrior(const std::vector<Correspondence>& corr, const Pose& prior, Candidate* c);
  void AddPriorCandidate(const std::vector<Correspondence>& corr, const PinholeCamera& camera,
                         const Pose& prior, CandidatePair* cand);
  void Choose(const std::vector<Correspondence>& corr, const Pose* prior, const CandidatePair& cand,
              PoseEstimate* out) const;
  void SetCovariance(const std::vector<Correspondence>& corr, const PinholeCamera& camera, int dof,
                     PoseEstimate* out) const;
  static Matrix6d Information(const std::vector<Correspondence>& corr, const PinholeCamera& camera,
                              const Pose& X);
};

double PoseEstimator::Impl::Chi2(const std::vector<Correspondence>& corr, const Pose& X,
                                 double* sum_sq_px) const {
  double chi2 = 0.0, ss = 0.0;
  for (std::size_t i = 0; i < corr.size(); ++i) {
    const Eigen::Vector3d pc = X * corr[i].p_T;
    if (!(pc.z() > kMinDepth)) return std::numeric_limits<double>::infinity();
    const Eigen::Vector2d r = Eigen::Vector2d(costs[i]->fx * pc.x() / pc.z() + costs[i]->cx,
                                              costs[i]->fy * pc.y() / pc.z() + costs[i]->cy) -
                              ideal[i];
    ss += r.squaredNorm();
    chi2 += HasPixelCovariance(corr[i]) ? (costs[i]->W * r).squaredNorm()
                                        : r.squaredNorm() / (corr[i].sigma_px * corr[i].sigma_px);
  }
  if (sum_sq_px != nullptr) *sum_sq_px = ss;
  if (nshape > 0) {
    const Eigen::Matrix3d R = X.rotation();
    for (std::size_t k = 0; k < nshape; ++k) {
      double r[3];
      if (!shape_costs[k]->Residual(R, X.translation(), r)) {
        return std::numeric_limits<double>::infinity();
      }
      chi2 += r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    }
  }
  return chi2;
}

Matrix6d PoseEstimator::Impl::Information(const std::vector<Correspondence>& corr,
                                          const PinholeCamera& camera, const Pose& X) {
  Matrix6d info = Matrix6d::Zero();
  for (const auto& c : corr) {
    const Eigen::Vector3d a = X.rotation() * c.p_T;
    const Eigen::Vector3d pc = a + X.translation();
    const double iz = 1.0 / pc.z();
    Eigen::Matrix<double, 2, 6> J;
    Eigen::Matrix<double, 2, 3> d;
    d << camera.fx * iz, 0.0, -camera.fx * pc.x() * iz * iz, 0.0, camera.fy * iz,
        -camera.fy * pc.y() * iz * iz;
    if (HasPixelCovariance(c)) {
      d = (Whitening(c.cov_px) * d).eval();
    } else {
      d /= c.sigma_px;
    }
    J.leftCols<3>() = d;
    J.rightCols<3>() = -d * Skew(a);
    info.noalias() += J.transpose() * J;
  }
  return info;
}

bool PoseEstimator::Impl::Refine(std::size_t n, Candidate* c) {
  double x[7];
  const Eigen::Quaterniond q0(c->X.rotation());
  for (int i = 0; i < 3; ++i) x[i] = c->X.translation()[i];
  x[3] = q0.x();
  x[4] = q0.y();
  x[5] = q0.z();
  x[6] = q0.w();
  ceres::Problem problem(problem_options);
  problem.AddParameterBlock(x, 7, &manifold);
  for (std::size_t i = 0; i < n; ++i) problem.AddResidualBlock(costs[i].get(), loss.get(), x);
  for (std::size_t k = 0; k < nshape; ++k)
    problem.AddResidualBlock(shape_costs[k].get(), nullptr, x);
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  // Keep the start if the solver failed or did not lower its (possibly robust) cost.
  if (!summary.IsSolutionUsable() || !(summary.final_cost <= summary.initial_cost)) return false;
  const Eigen::Quaterniond q = Eigen::Map<const Eigen::Quaterniond>(x + 3).normalized();
  c->X = Pose(q.toRotationMatrix(), Eigen::Vector3d(x[0], x[1], x[2]));
  c->iterations = static_cast<int>(summary.iterations.size());
  return true;
}

PoseEstimator::PoseEstimator(const PoseEstimatorOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
  impl_->options_problem = options.Validate();
  impl_->problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  impl_->problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  impl_->problem_options.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  impl_->problem_options.enable_fast_removal = false;
  auto& so = impl_->solver_options;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = 1e-10;
  so.gradient_tolerance = 1e-10;
  so.parameter_tolerance = 1e-9;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  so.num_threads = 1;
  switch (options.loss) {
    case RobustLoss::kNone:
      break;
    case RobustLoss::kHuber:
      impl_->loss = std::make_unique<ceres::HuberLoss>(options.loss_scale);
      break;
    case RobustLoss::kCauchy:
      impl_->loss = std::make_unique<ceres::CauchyLoss>(options.loss_scale);
      break;
  }
}

PoseEstimator::~PoseEstimator() = default;

const PoseEstimatorOptions& PoseEstimator::options() const { return impl_->options; }

PoseEstimate PoseEstimator::Estimate(const std::vector<Correspondence>& corr,
                                     const PinholeCamera& camera, const Pose* prior,
                                     bool also_start_from_prior) {
  PoseEstimate out;
  Impl& m = *impl_;
  const std::size_t n = corr.size();
  out.num_points = static_cast<int>(n);
  if (!m.CheckInputs(corr, camera, &out)) return out;
  m.SetUpPointCosts(corr, camera);
  if (Flatness(m.flat) < 1e-14) {
    out.message = "image points are collinear: the target plane is seen edge-on";
    return out;
  }
  m.qs.resize(n);
  for (std::size_t i = 0; i < n; ++i) m.qs[i] = corr[i].p_T.head<2>();
  const bool degenerate = !HomographyDetermined(m.qs);
  // Without a homography (3 of 4 points collinear: paper-dots with a corner hidden next to
  // the marked edge) the points fix the turn of the plane about that line poorly (see the
  // header); the imaged disc shapes observe it: add their residuals (chi2 then counts them).
  m.nshape = 0;
  if (degenerate) m.SetUpShapeCosts(corr, camera);
  // Residual degrees of freedom: 2 per point and 2 per disc shape (3 residuals on a
  // unit-determinant shape) less the pose's 6.
  const int dof = static_cast<int>(2 * n + 2 * m.nshape) - 6;
  CandidatePair cand = m.StartCandidates(corr, degenerate);
  if (cand.n == 0 && prior != nullptr) {
    // No usable closed-form start (e.g. 3 of 4 points collinear): start from the prior.
    Candidate c{*prior, m.Chi2(corr, *prior, nullptr), 0};
    if (std::isfinite(c.chi2)) cand.c[cand.n++] = c;
  }
  if (cand.n == 0) {
    out.message = "no IPPE solution puts all points in front of the camera";
    return out;
  }
  RankByChi2(&cand);
  if (m.options.refine) m.RefineCandidates(corr, camera, prior, also_start_from_prior, dof, &cand);
  RankByChi2(&cand);
  m.Choose(corr, prior, cand, &out);
  if (m.options.compute_covariance) m.SetCovariance(corr, camera, dof, &out);
  return out;
}

// Options, camera (validated when it changes) and correspondences; false (with out's
// status and message) where they cannot give a pose. Leaves the plane coordinates in flat.
bool PoseEstimator::Impl::CheckInputs(const std::vector<Correspondence>& corr,
                                      const PinholeCamera& camera, PoseEstimate* out) {
  const std::size_t n = corr.size();
  if (!options_problem.empty()) {
    out->message = "invalid options: " + options_problem;
    return false;
  }
  if (!(camera_valid && camera == camera_ok)) {  // validated when it changes
    camera_valid = false;
    if (const std::string err = camera.Validate(); !err.empty()) {
      out->message = "invalid camera: " + err;
      return false;
    }
    camera_ok = camera;
    camera_valid = true;
  }
  if (n < 4) {
    out->status = Status::kTooFewFeatures;
    out->message = "need at least 4 correspondences, got " + std::to_string(n);
    return false;
  }
  if (!AllFinite(corr)) {
    out->message = "non-finite coordinates, non-positive sigma or covariance";
    return false;
  }
  flat.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (std::abs(corr[i].p_T.z()) > 1e-9) {
      out->message = "target points must lie in the plane z = 0 of T";
      return false;
    }
    flat[i] = corr[i].p_T.head<2>();
  }
  if (Flatness(flat) < 1e-10) {
    out->message = "target points are collinear (or coincident)";
    return false;
  }
  return true;
}

// Ideal (undistorted) pixels, the per-point cost functions, and the normalized image points
// into flat.
void PoseEstimator::Impl::SetUpPointCosts(const std::vector<Correspondence>& corr,
                                          const PinholeCamera& camera) {
  const std::size_t n = corr.size();
  ideal.resize(n);
  if (camera.HasDistortion()) {
    // Newton to round-off (core/lens.h); OpenCV's fixed-count iteration where it has no
    // answer (outside the model's monotonic domain), so the point still has a value.
    img.resize(n);
    for (std::size_t i = 0; i < n; ++i) img[i] = cv::Point2d(corr[i].uv.x(), corr[i].uv.y());
    const std::vector<cv::Point2d> und = UndistortWithOpenCv(camera, img);
    for (std::size_t i = 0; i < n; ++i) {
      const std::optional<Eigen::Vector2d> x = Undistort(camera, camera.ToNormalized(corr[i].uv));
      ideal[i] = x ? camera.ToPixel(*x) : Eigen::Vector2d(und[i].x, und[i].y);
    }
  } else {
    for (std::size_t i = 0; i < n; ++i) ideal[i] = corr[i].uv;
  }
  while (costs.size() < n) costs.push_back(std::make_unique<PointCost>());
  for (std::size_t i = 0; i < n; ++i) {
    PointCost& c = *costs[i];
    c.p_T = corr[i].p_T;
    c.uv = ideal[i];
    c.inv_sigma = 1.0 / corr[i].sigma_px;
    c.full = HasPixelCovariance(corr[i]);
    c.W = c.full ? Whitening(corr[i].cov_px) : Eigen::Matrix2d::Identity();
    c.fx = camera.fx;
    c.fy = camera.fy;
    c.cx = camera.cx;
    c.cy = camera.cy;
    flat[i] = camera.ToNormalized(ideal[i]);
  }
}

// One shape residual per correspondence with disc moments, the first nshape of shape_costs.
void PoseEstimator::Impl::SetUpShapeCosts(const std::vector<Correspondence>& corr,
                                          const PinholeCamera& camera) {
  for (std::size_t i = 0; i < corr.size(); ++i) {
    const Eigen::Matrix2d& S = corr[i].moments;  // positive definite, or not a disc
    if (!S.allFinite() || !(S.determinant() > 0.0) || !(S.trace() > 0.0)) continue;
    if (shape_costs.size() <= nshape) shape_costs.push_back(std::make_unique<ShapeCostFunction>());
    ShapeCostFunction& c = *shape_costs[nshape++];
    c.p_T = corr[i].p_T.head<2>();
    c.SetMeasured(S);
    c.inv_sigma = 1.0 / ShapeSigma(corr[i].sigma_px, 2.0 * std::pow(S.determinant(), 0.25));
    c.K = IntrinsicMatrix(camera);
  }
}

// IPPE on normalized coordinates: both solutions; drop any that puts a point behind.
// (P3P and SQPnP where the points do not determine a homography; RefineFrom's start.)
CandidatePair PoseEstimator::Impl::StartCandidates(const std::vector<Correspondence>& corr,
                                                   bool degenerate) {
  if (forced_start == nullptr && degenerate) return DegenerateCandidates(corr);
  CandidatePair cand;
  Pose sols[2];
  const int ns = forced_start != nullptr ? 1 : Ippe(qs, flat, sols);
  if (forced_start != nullptr) sols[0] = *forced_start;
  for (int k = 0; k < ns; ++k) {
    Candidate c{sols[k], 0.0, 0};
    c.chi2 = Chi2(corr, c.X, nullptr);
    if (std::isfinite(c.chi2)) cand.c[cand.n++] = c;
  }
  return cand;
}

// The two best starts after a refinement each (a P3P root can sit far from its basin's
// minimum in chi2 terms, so starts are compared refined).
CandidatePair PoseEstimator::Impl::DegenerateCandidates(const std::vector<Correspondence>& corr) {
  CandidatePair cand;
  DegenerateStarts(qs, flat, &starts);
  for (const Pose& X0 : starts) {
    Candidate c{X0, 0.0, 0};
    if (!std::isfinite(Chi2(corr, c.X, nullptr))) continue;
    if (options.refine && !Refine(corr.size(), &c)) continue;
    c.chi2 = Chi2(corr, c.X, nullptr);
    if (!std::isfinite(c.chi2)) continue;
    KeepDistinct(c, &cand);
  }
  return cand;
}

// Refine the better candidate; refine the other one too unless it lies in the same basin
// (within Mahalanobis distance 1 of the refined first) or is far worse. The prior is a
// start too where asked, or where the closed-form start converged to a poor fit.
void PoseEstimator::Impl::RefineCandidates(const std::vector<Correspondence>& corr,
                                           const PinholeCamera& camera, const Pose* prior,
                                           bool also_start_from_prior, int dof,
                                           CandidatePair* cand) {
  RefineKeepingStart(corr, &cand->c[0]);
  if (cand->n == 2) RefineSecond(corr, camera, cand);
  if (prior != nullptr && also_start_from_prior) AddPriorCandidate(corr, camera, *prior, cand);
  if (prior != nullptr && cand->n < 2 &&
      cand->c[0].chi2 > 9.0 * static_cast<double>(dof + 6) + 25.0) {
    Candidate c;
    if (RefineFromPrior(corr, *prior, &c) && c.chi2 < cand->c[0].chi2) cand->c[0] = c;
  }
}

// *c refined, where the refinement succeeds with a finite chi2.
void PoseEstimator::Impl::RefineKeepingStart(const std::vector<Correspondence>& corr,
                                             Candidate* c) {
  Candidate r = *c;
  if (!Refine(corr.size(), &r)) return;
  const double chi2 = Chi2(corr, r.X, nullptr);
  if (std::isfinite(chi2)) {
    r.chi2 = chi2;
    *c = r;
  }
}

// The second candidate refined, or dropped where it is (or converges to) the first.
void PoseEstimator::Impl::RefineSecond(const std::vector<Correspondence>& corr,
                                       const PinholeCamera& camera, CandidatePair* cand) {
  const Matrix6d info = Information(corr, camera, cand->c[0].X);
  const auto mahalanobis2 = [&](const Pose& X) {
    const Vector6d d = PoseError(X, cand->c[0].X);
    return d.dot(info * d);
  };
  const double f = options.second_candidate_chi2_factor;
  if (mahalanobis2(cand->c[1].X) < 1.0) {
    cand->n = 1;
  } else if (f <= 0.0 || cand->c[1].chi2 < f * (cand->c[0].chi2 + options.ambiguity_chi2_gap +
                                                2.0 * static_cast<double>(corr.size()))) {
    RefineKeepingStart(corr, &cand->c[1]);
    if (mahalanobis2(cand->c[1].X) < 1e-4) cand->n = 1;
  }
}

// *c: the prior as a start, refined; false where its chi2 is not finite or the refinement
// fails.
bool PoseEstimator::Impl::RefineFromPrior(const std::vector<Correspondence>& corr,
                                          const Pose& prior, Candidate* c) {
  *c = Candidate{prior, Chi2(corr, prior, nullptr), 0};
  if (!std::isfinite(c->chi2) || !Refine(corr.size(), c)) return false;
  c->chi2 = Chi2(corr, c->X, nullptr);
  return true;
}

// also_start_from_prior: the refined prior is a candidate unless it converged to the first
// one; it replaces the worse of two.
void PoseEstimator::Impl::AddPriorCandidate(const std::vector<Correspondence>& corr,
                                            const PinholeCamera& camera, const Pose& prior,
                                            CandidatePair* cand) {
  Candidate c;
  if (!RefineFromPrior(corr, prior, &c)) return;
  const Matrix6d info = Information(corr, camera, cand->c[0].X);
  const Vector6d d = PoseError(c.X, cand->c[0].X);
  if (!(d.dot(info * d) > 1e-4)) return;
  if (cand->n < 2) {
    cand->c[cand->n++] = c;
  } else if (c.chi2 < std::max(cand->c[0].chi2, cand->c[1].chi2)) {
    cand->c[cand->c[0].chi2 > cand->c[1].chi2 ? 0 : 1] = c;
  }
}

// The ranked candidates into out and the chosen one: the first, or the closer to the prior
// in rotation where both are within ambiguity_chi2_gap (kAmbiguous without a prior).
void PoseEstimator::Impl::Choose(const std::vector<Correspondence>& corr, const Pose* prior,
                                 const CandidatePair& cand, PoseEstimate* out) const {
  int chosen = 0;
  out->status = Status::kOk;
  if (cand.n == 2 && cand.c[1].chi2 - cand.c[0].chi2 < options.ambiguity_chi2_gap) {
    if (prior != nullptr) {
      chosen =
          RotationDistance(cand.c[1].X, *prior) < RotationDistance(cand.c[0].X, *prior) ? 1 : 0;
      out->used_prior = true;
    } else {
      out->status = Status::kAmbiguous;
      out->message = "two planar solutions with chi2 " + std::to_string(cand.c[0].chi2) + " and " +
                     std::to_string(cand.c[1].chi2) + "; no prior to decide";
    }
  }
  out->num_candidates = cand.n;
  for (int k = 0; k < cand.n; ++k) {
    out->candidates[k] = cand.c[k].X;
    out->candidate_chi2[k] = cand.c[k].chi2;
  }
  const Candidate& best = cand.c[chosen];
  out->X_CT = best.X;
  out->iterations = best.iterations;
  double ss = 0.0;
  out->chi2 = Chi2(corr, best.X, &ss);
  out->rms_reprojection_px = std::sqrt(ss / static_cast<double>(corr.size()));
  if (prior != nullptr) {
    out->prior_consistent =
        RotationDistance(best.X, *prior) < options.prior_gate_deg * M_PI / 180.0;
    if (!out->prior_consistent && out->status == Status::kOk) {
      out->message = "estimate is more than prior_gate_deg from the prior";
    }
  }
}

// Gauss–Newton covariance (JᵀWJ)⁻¹ with whitened rows, at the chosen estimate.
void PoseEstimator::Impl::SetCovariance(const std::vector<Correspondence>& corr,
                                        const PinholeCamera& camera, int dof,
                                        PoseEstimate* out) const {
  const Matrix6d info = Information(corr, camera, out->X_CT);
  Eigen::LDLT<Matrix6d> ldlt(info);
  if (ldlt.info() == Eigen::Success && ldlt.isPositive()) {
    out->covariance = ldlt.solve(Matrix6d::Identity());
    if (options.covariance_from_residuals && dof > 0) {
      out->covariance *= out->chi2 / static_cast<double>(dof);
    }
  } else {
    out->message += out->message.empty() ? "" : "; ";
    out->message += "information matrix singular: no covariance";
  }
}

PoseEstimate PoseEstimator::RefineFrom(const std::vector<Correspondence>& corr,
                                       const PinholeCamera& camera, const Pose& start) {
  impl_->forced_start = &start;
  PoseEstimate out = Estimate(corr, camera, nullptr, false);
  impl_->forced_start = nullptr;
  return out;
}

namespace {

// χ² and the RMS reprojection error (pixels, through the lens model) of out->X_CT.
void SetReprojection(const std::vector<Correspondence>& corr, const PinholeCamera& camera,
                     PoseEstimate* out) {
  double ss = 0.0;
  for (const auto& c : corr) {
    const Eigen::Vector3d pc = out->X_CT * c.p_T;
    const Eigen::Vector2d r2 = (camera.HasDistortion() ? DistortedPixel(camera, pc)
                                                       : camera.ToPixel(ProjectNormalized(pc))) -
                               c.uv;
    ss += r2.squaredNorm();
    out->chi2 += HasPixelCovariance(c) ? (Whitening(c.cov_px) * r2).squaredNorm()
                                       : r2.squaredNorm() / (c.sigma_px * c.sigma_px);
  }
  out->rms_reprojection_px = std::sqrt(ss / static_cast<double>(corr.size()));
}

}  // namespace

PoseEstimate EstimatePoseOpenCv(const std::string& method, const std::vector<Correspondence>& corr,
                                const PinholeCamera& camera) {
  PoseEstimate out;
  out.num_points = static_cast<int>(corr.size());
  int flag = 0;
  if (method == "iterative") {
    flag = cv::SOLVEPNP_ITERATIVE;
  } else if (method == "sqpnp") {
    flag = cv::SOLVEPNP_SQPNP;
  } else if (method == "ippe") {
    flag = cv::SOLVEPNP_IPPE;
  } else {
    out.message = "unknown OpenCV method '" + method + "'";
    return out;
  }
  if (corr.size() < 4) {
    out.status = Status::kTooFewFeatures;
    out.message = "need at least 4 correspondences";
    return out;
  }
  std::vector<cv::Point3d> obj(corr.size());
  std::vector<cv::Point2d> img(corr.size());
  for (std::size_t i = 0; i < corr.size(); ++i) {
    obj[i] = cv::Point3d(corr[i].p_T.x(), corr[i].p_T.y(), corr[i].p_T.z());
    img[i] = cv::Point2d(corr[i].uv.x(), corr[i].uv.y());
  }
  const cv::Matx33d K(camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1);
  // solvePnP knows only the plumb_bob family: a fisheye's points are undistorted first.
  const bool fisheye = camera.distortion_model == "equidistant" && camera.HasDistortion();
  if (fisheye) img = UndistortWithOpenCv(camera, img);
  const std::vector<double> no_distortion;
  cv::Vec3d r, t;
  try {
    if (!cv::solvePnP(obj, img, K, fisheye ? no_distortion : camera.distortion, r, t, false,
                      flag)) {
      out.message = "solvePnP returned false";
      return out;
    }
  } catch (const cv::Exception& e) {
    out.message = std::string("solvePnP failed: ") + e.what();
    return out;
  }
  const Eigen::Vector3d w(r[0], r[1], r[2]), p(t[0], t[1], t[2]);
  if (!w.allFinite() || !p.allFinite()) {
    out.message = "solvePnP returned a non-finite pose";
    return out;
  }
  out.X_CT = Pose::FromTranslationThetaU(p, w);
  out.status = Status::kOk;
  SetReprojection(corr, camera, &out);
  out.num_candidates = 1;
  out.candidates[0] = out.X_CT;
  out.candidate_chi2[0] = out.chi2;
  return out;
}

}  // namespace pulsevs::vision
