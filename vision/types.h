#pragma once
// Shared vocabulary of the vision module: outcome status and 2D–3D correspondences.
#include <Eigen/Core>
#include <string>

#include "core/enum_names.h"

namespace pulsevs::vision {

// Outcome of detection or pose estimation. Expected failures are statuses, never throws.
enum class Status {
  kOk,              // a pose (or a full set of detections) is available
  kTooFewFeatures,  // fewer than 4 usable correspondences
  kAmbiguous,       // two planar solutions explain the data equally well and no prior decides
  kLost,            // the target was not found in the image
  kFailed,          // degenerate input (collinear, non-finite, behind the camera) or no solution
};
constexpr auto EnumNames(Status) {
  return std::to_array<EnumName<Status>>({{Status::kOk, "ok"},
                                          {Status::kTooFewFeatures, "too_few_features"},
                                          {Status::kAmbiguous, "ambiguous"},
                                          {Status::kLost, "lost"},
                                          {Status::kFailed, "failed"}});
}

// One target point (in T, metres) matched to one measured pixel (OpenCV convention) with
// its pixel covariance: cov_px (px², symmetric positive definite) where it is not zero, else
// isotropic with standard deviation sigma_px (pixels, > 0). The detector fills both (sigma_px
// then the root of the mean of cov_px's diagonal, for what wants one number); the estimator
// whitens by cov_px where it is set and by sigma_px, bit for bit as before, where it is zero.
struct Correspondence {
  Eigen::Vector3d p_T = Eigen::Vector3d::Zero();
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  double sigma_px = 1.0;
  Eigen::Matrix2d cov_px = Eigen::Matrix2d::Zero();
  int feature_index = -1;  // index into PlanarTarget::features, or -1 - k for markers[k]
  // For a disc: the second central moments of its imaged ellipse (px²); zero if unknown.
  Eigen::Matrix2d moments = Eigen::Matrix2d::Zero();
};

// How far the shape of a measured ellipse (second moments S) is from the shape J Jᵀ of a
// small disc imaged with Jacobian J (core/camera.h HomographyJacobian): Σ (log λ)² over the
// eigenvalues λ of (J Jᵀ)⁻¹ S with both scaled to unit determinant, so size (and, to first
// order, a small isotropic blur) does not count. 0 for the same shape; 0.013 for a circle
// against the prediction of a 23° tilt; 1.85 against a 67° one. 1e3 if S or J is singular.
double EllipseShapeMismatch(const Eigen::Matrix2d& S, const Eigen::Matrix2d& J);

// Whether c carries a full pixel covariance (cov_px not all zero).
inline bool HasPixelCovariance(const Correspondence& c) { return !(c.cov_px.array() == 0.0).all(); }

// c's pixel covariance: cov_px, or sigma_px² I.
inline Eigen::Matrix2d PixelCovariance(const Correspondence& c) {
  return HasPixelCovariance(c)
             ? c.cov_px
             : Eigen::Matrix2d(c.sigma_px * c.sigma_px * Eigen::Matrix2d::Identity());
}

}  // namespace pulsevs::vision
