#pragma once
// Image -> pose: detection, pose estimation, perspective-bias correction of disc centres,
// covariance. This is what the closed loop calls once per vision period.
//
// For disc targets the measured centres are imaged-ellipse centres; the pipeline estimates
// the pose, subtracts each disc's ellipse-centre offset at that estimate
// (ImagedDiscCentreOffset, dual conic), and re-estimates (`correction_iterations` times).
// When features are missing (partial occlusion) the detected markers join the
// correspondences. The prior (e.g. the previous estimate or a prediction) both narrows the
// search and resolves the planar two-fold ambiguity.
#include <memory>
#include <string>

#include "core/camera.h"
#include "core/image.h"
#include "core/pose.h"
#include "core/target.h"
#include "vision/detector.h"
#include "vision/pose_estimator.h"

namespace pulsevs::vision {

struct VisionOptions {
  DetectorOptions detector;
  PoseEstimatorOptions pose;
  int correction_iterations = 1;  // perspective-bias correction passes (0 = off)
  std::string Validate() const;
};

struct VisionResult {
  Status status = Status::kFailed;
  std::string message;
  Pose X_CT;                               // valid for kOk (and kAmbiguous)
  Matrix6d covariance = Matrix6d::Zero();  // of δ = (δp, δθ), pose_estimator.h
  double rms_reprojection_px = 0.0;
  std::vector<Correspondence> correspondences;  // as used (bias-corrected pixels)
  Detection detection;                          // raw detections, missing, spurious
  PoseEstimate pose;                            // details of the last estimate
  bool ok() const { return status == Status::kOk; }
};

class VisionPipeline {
 public:
  VisionPipeline(const PlanarTarget& target, const VisionOptions& options = {});
  ~VisionPipeline();
  VisionPipeline(const VisionPipeline&) = delete;
  VisionPipeline& operator=(const VisionPipeline&) = delete;

  VisionResult Estimate(const Image8& image, const PinholeCamera& camera,
                        const Pose* prior = nullptr);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pulsevs::vision
