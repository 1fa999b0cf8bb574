#pragma once
// The vision study on rendered images: `pulsevs pose-study --rendered`.
#include <string>

#include "core/target.h"
#include "io/target_io.h"
#include "vision/pose_study.h"

namespace pulsevs::studies {

// The image asset of a rendered study's target (paper-square has none: an InputError).
io::TargetAsset LoadImageAsset(const std::string& name);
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

}  // namespace pulsevs::studies
