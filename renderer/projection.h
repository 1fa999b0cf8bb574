#pragma once
// Pure geometry shared by the renderer, its tests and the CLI overlay (Eigen only, no GL).
//
// GL projection matching OpenCV's pixel convention exactly. A camera-frame point
// p_C = (X, Y, Z) maps to clip coordinates P * (X, Y, Z, 1) with w = Z and
//   x_ndc = 2 (u + 0.5) / W − 1,   y_ndc = 2 (v + 0.5) / H − 1,
// where (u, v) = (fx X/Z + cx, fy Y/Z + cy) is the OpenCV pixel (centre of pixel (0, 0) at
// (0, 0)). GL puts pixel centres at half-integers, hence the + 0.5. Image row v lands in GL
// window row v (GL's "bottom" row is image row 0), so glReadPixels returns the rows top row
// first, as Image8 stores them: no flip is needed. Depth: Z = near → −1, Z = far → +1.
#include <Eigen/Core>

#include "core/camera.h"
#include "core/pose.h"

namespace pulsevs::renderer {

// The 4x4 GL projection matrix (column vectors, clip = P * [p_C; 1]) for `camera`.
Eigen::Matrix4d GlProjection(const PinholeCamera& camera, double near_m, double far_m);

// The plane-to-pixel homography is core's PlaneToPixelHomography (core/camera.h).

// The image of the circle of radius `radius_m` centred at `centre_T` (z = 0) of the target
// plane: the point conic C = H⁻ᵀ Cc H⁻¹ in pixels, (u, v, 1) C (u, v, 1)ᵀ < 0 inside. The
// ellipse centre is read from the dual conic C* = H Cc⁻¹ Hᵀ (the pole of the line at
// infinity): (C*(0,2), C*(1,2)) / C*(2,2). Under perspective it is NOT the projection of
// the disc's centre (the offset grows with the radius squared).
struct ImageEllipse {
  Eigen::Matrix3d conic;   // point conic, x^T conic x < 0 inside the ellipse
  Eigen::Vector2d centre;  // ellipse centre, pixels
  Eigen::Vector2d axes;    // semi-axes (major, minor), pixels
  double angle_rad = 0.0;  // direction of the major axis from +u towards +v
  bool valid = false;      // false if the circle does not image to a finite ellipse
  // True for pixel (u, v) inside the ellipse grown by `margin_px` along its axes.
  bool Contains(double u, double v, double margin_px = 0.0) const;
};
ImageEllipse ImageOfCircle(const Pose& X_CT, const PinholeCamera& camera,
                           const Eigen::Vector3d& centre_T, double radius_m);

// OpenCV pixel of a target point (no distortion).
Eigen::Vector2d ProjectToPixel(const Pose& X_CT, const PinholeCamera& camera,
                               const Eigen::Vector3d& p_T);

}  // namespace pulsevs::renderer
