#include "renderer/projection.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>

namespace pulsevs::renderer {

Eigen::Matrix4d GlProjection(const PinholeCamera& camera, double near_m, double far_m) {
  const double W = camera.width, H = camera.height;
  Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
  P(0, 0) = 2.0 * camera.fx / W;
  P(0, 2) = 2.0 * (camera.cx + 0.5) / W - 1.0;
  P(1, 1) = 2.0 * camera.fy / H;
  P(1, 2) = 2.0 * (camera.cy + 0.5) / H - 1.0;
  P(2, 2) = (far_m + near_m) / (far_m - near_m);
  P(2, 3) = -2.0 * far_m * near_m / (far_m - near_m);
  P(3, 2) = 1.0;
  return P;
}

bool ImageEllipse::Contains(double u, double v, double margin_px) const {
  if (!valid) return false;
  const Eigen::Vector2d d(u - centre.x(), v - centre.y());
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  const double x = c * d.x() + s * d.y();
  const double y = -s * d.x() + c * d.y();
  const double a = axes.x() + margin_px, b = axes.y() + margin_px;
  return (x * x) / (a * a) + (y * y) / (b * b) <= 1.0;
}

ImageEllipse ImageOfCircle(const Pose& X_CT, const PinholeCamera& camera,
                           const Eigen::Vector3d& centre_T, double radius_m) {
  ImageEllipse e;
  const Eigen::Matrix3d H = PlaneToPixelHomography(X_CT, camera);
  const double x0 = centre_T.x(), y0 = centre_T.y(), r2 = radius_m * radius_m;
  Eigen::Matrix3d Cc;
  Cc << 1.0, 0.0, -x0, 0.0, 1.0, -y0, -x0, -y0, x0 * x0 + y0 * y0 - r2;
  const Eigen::Matrix3d Hinv = H.inverse();
  e.conic = Hinv.transpose() * Cc * Hinv;
  const std::optional<Eigen::Vector2d> c = ImagedCircleCentre(H, centre_T.head<2>(), radius_m);
  if (!c) return e;
  e.centre = *c;
  const Eigen::Vector3d ch(e.centre.x(), e.centre.y(), 1.0);
  const double k = ch.dot(e.conic * ch);
  if (!(k < 0.0)) return e;
  const Eigen::Matrix2d A = e.conic.topLeftCorner<2, 2>() / (-k);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(0.5 * (A + A.transpose()));
  const Eigen::Vector2d lam = es.eigenvalues();  // ascending
  if (!(lam(0) > 0.0)) return e;
  e.axes = Eigen::Vector2d(1.0 / std::sqrt(lam(0)), 1.0 / std::sqrt(lam(1)));
  e.angle_rad = std::atan2(es.eigenvectors()(1, 0), es.eigenvectors()(0, 0));
  e.valid = true;
  return e;
}

Eigen::Vector2d ProjectToPixel(const Pose& X_CT, const PinholeCamera& camera,
                               const Eigen::Vector3d& p_T) {
  return camera.ToPixel(ProjectNormalized(X_CT * p_T));
}

}  // namespace pulsevs::renderer
