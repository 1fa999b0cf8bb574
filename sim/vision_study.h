#pragma once
// Rendered-image variants of the vision studies (tools wire renderer and vision together):
// `pulsevs pose-study --rendered` and `pulsevs bench vision`.
#include <string>

#include "core/target.h"
#include "vision/pose_study.h"

namespace pulsevs::sim {

// Loads a study target: "paper-square" (built in, no assets) or a target asset name/path.
PlanarTarget LoadStudyTarget(const std::string& name);

// Monte Carlo on rendered images: o.sigmas_px are the renderer's additive gray-level noise
// σ; each trial renders the target at the true pose with a fresh noise seed, detects it
// (no prior) and estimates the pose. Rows as RunPoseStudy; crb_* is the bound for the
// empirical RMS centre error of the detector at that noise (so ratio ≈ 1 says the pose is
// as good as its centres allow), pred_* is the pipeline's covariance. A first row per
// pose at sigma 0 is the noise-free render: its rms_* are the absolute bias.
// Returns the table as `format` (markdown or csv).
std::string RunRenderedPoseStudy(const vision::PoseStudyOptions& o, const std::string& target_name,
                                 const std::string& format);

// `pulsevs bench vision`: detection + pose + covariance per rendered frame of `target`
// (tilted study pose), cold (no prior) and tracking (the true pose as prior). Returns JSON
// with median_ms (= tracking, as in the closed loop).
struct BenchVisionOptions {
  std::string target = "paper-dots";
  std::string camera;  // camera YAML; empty: the built-in 640x480
  int frames = 500, warmup = 20;
};
std::string BenchVision(const BenchVisionOptions& o);

}  // namespace pulsevs::sim
