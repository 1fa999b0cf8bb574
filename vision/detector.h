#pragma once
// Feature detection for the shipped planar targets, and assignment to the target's points.
//
// Discs (paper-dots, circle-grid): dark ink on a bright plate. A coarse scan (every
// `seed_stride` px) labels dark samples (Otsu threshold per search window); each component
// is refined at full resolution in a window centred on it: the centre is the
// gray-level-weighted centroid w = clamp((paper − I)/(paper − ink), 0, 1), i.e. the area
// centroid of the anti-aliased ellipse. Blobs that touch the window or image border, are
// not elliptical (shape test on the second moments) or are too small/large are rejected.
// The per-centre covariance (2 × 2, Correspondence::cov_px) is propagated from the gray noise
// through the weights: as rendered, each window pixel's weight variance from a normal clipped
// at 0/255 and clamped to [ink, paper] (+ 1/12 rounding) at its noise-free level (the blob's
// radial profile), with the noise σ before the clip from the rim's upper tail; on a smoothed
// frame, the frame's noise through the weights' linear part. sigma_floor_px² I is added (the
// render's own error).
// The measured centre is the ellipse centre, not the projected disc centre: the pipeline
// (pipeline.h) corrects it at the current pose estimate (ImagedDiscCentreOffset).
//
// Assignment:
//  - with a prior pose: each feature/marker takes the nearest unused blob of plausible size
//    within a gate around its predicted position; the rest are spurious;
//  - without a prior: 4-blob quadrilaterals from the convex hull of feature-sized blobs are
//    matched to the target's 4 outer corners (4 cyclic orders, orientation fixed because
//    the printed face is seen), the homography predicts every feature and marker, and the
//    hypothesis matching most features (then markers, then lowest residual) wins. The
//    target's markers break its symmetry (paper-dots: the orientation dot). A target with
//    no marker whose hypotheses tie (circle-grid, checkerboard: 180° symmetric) is assigned
//    by convention — target +x towards image +u — and flagged `by_convention`;
//  - without a prior, an outer corner hidden (targets with markers): 3 hull blobs at 3 of
//    the 4 corners, the affine map through them predicting the rest. Three corners and a
//    marker on an edge also fit the mirror assignment (the third disc next to the other end
//    of the marked edge), so these hypotheses are ranked by how well the predicted ellipse
//    shapes (∝ A Aᵀ) match the blobs' second moments; a rival within 3× + 0.2 of the best
//    is kAmbiguous.
// Checkerboard corners: cv::findChessboardCorners (no prior) or the prediction (prior),
// then cv::cornerSubPix. Without a prior, OpenCV's order (row-major from one end) is put in
// the target's order by the colours of the squares beyond the first and the last corner
// where they differ (odd × even squares, PlanarTarget::first_square known); otherwise the
// board is 180° symmetric and assigned by convention, flagged `by_convention`. With a prior,
// a corner refined more than half its window from its prediction (the camera moved that far
// since the prior) has the board found again, its corners taken in the grid order nearest
// the predictions: the assignment follows the prior, through a half-turn too.
//
// Status: kOk (all features assigned), kOk with `partial` (some features missing:
// occluded or out of view, listed in `missing`, ≥ 4 assigned), kTooFewFeatures (< 4
// features assigned; `missing` lists them), kLost (no plausible target), kAmbiguous
// (hypotheses tie and the target has markers that were not found).
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/pose.h"
#include "core/target.h"
#include "vision/types.h"

namespace pulsevs::vision {

struct DetectorOptions {
  int seed_stride = 3;         // px between coarse samples (a disc needs r ≳ 0.75 stride)
  int threshold = -1;          // ink/plate gray level; -1: Otsu per search window
  double min_contrast = 30.0;  // plate − ink, gray levels
  double min_radius_px = 2.0;  // equivalent radius sqrt(area/π)
  double max_radius_px = 120.0;
  double max_shape_error = 0.25;  // |area / (4π sqrt(det Σ)) − 1|: 0 for a sharp ellipse,
                                  // R²/(R² + 4σ²) − 1 for a disc blurred by σ px
  double size_tolerance = 0.5;    // |log(area / predicted area)| allowed when assigning
  double gate_fraction = 0.3;     // assignment gate, fraction of the nearest-neighbour spacing
  double track_margin_px = 8.0;   // search margin around predicted blobs when tracking
  double sigma_floor_px = 4e-4;   // px, added in quadrature to each centre's σ (render error)
  int corner_window_px = 5;       // cornerSubPix half window
  // Strong image noise: when the noise estimated from the frame (median absolute difference
  // of horizontal neighbours, as a Gaussian σ) exceeds smooth_above_sigma gray levels, the
  // frame is smoothed by a Gaussian of smooth_sigma_px before discs are segmented and
  // measured (symmetric: disc centres stay put; the noise drops ~3.5× at 1.5 px). Below it
  // the frame is used as rendered. smooth_above_sigma 0 disables.
  double smooth_above_sigma = 10.0;
  double smooth_sigma_px = 1.5;
  std::string Validate() const;
};

struct Blob {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  // gray-weighted centroid, pixels
  double area_px = 0.0;
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();     // second central moments
  double ink = 0.0, paper = 0.0;                     // gray levels
  double sigma_px = 0.0;                             // centre σ, √(mean of cov_px's diagonal)
  Eigen::Matrix2d cov_px = Eigen::Matrix2d::Zero();  // centre covariance, px²
};

struct Detection {
  Status status = Status::kLost;
  std::string message;
  // Assigned features (feature_index ≥ 0) in target order, then assigned markers
  // (feature_index = −1 − k). Pixels as measured (ellipse centres for discs).
  std::vector<Correspondence> features;
  std::vector<Correspondence> markers;
  std::vector<int> missing;               // feature indices not found
  std::vector<Eigen::Vector2d> spurious;  // blobs not assigned
  int num_blobs = 0;
  bool partial = false;
  bool by_convention = false;
  bool used_prior = false;
};

class TargetDetector {
 public:
  TargetDetector(const PlanarTarget& target, const DetectorOptions& options = {});
  ~TargetDetector();
  TargetDetector(const TargetDetector&) = delete;
  TargetDetector& operator=(const TargetDetector&) = delete;

  // `prior` (X_CT), if given, predicts where to look and decides the assignment.
  Detection Detect(const Image8& image, const PinholeCamera& camera, const Pose* prior = nullptr);

  // Blobs only (for tests and diagnostics): dark elliptical blobs in the whole image.
  std::vector<Blob> FindBlobs(const Image8& image);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Offset (imaged ellipse centre − projected disc centre) in pixels of a disc of `radius_m`
// centred at `centre_T` on the target plane seen at X_CT (the ellipse centre is core's
// ImagedCircleCentre). Subtract it from a measured centre. With lens distortion
// (camera.HasDistortion()): the centroid of the distorted image of the disc minus the
// distorted pixel of its centre (core/lens.h DistortedDiscCentroid, DistortedPixel).
Eigen::Vector2d ImagedDiscCentreOffset(const Pose& X_CT, const PinholeCamera& camera,
                                       const Eigen::Vector3d& centre_T, double radius_m);

}  // namespace pulsevs::vision
