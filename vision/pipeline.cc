#include "vision/pipeline.h"

#include <sstream>

namespace pulsevs::vision {

std::string VisionOptions::Validate() const {
  if (std::string e = detector.Validate(); !e.empty()) return "detector: " + e;
  if (std::string e = pose.Validate(); !e.empty()) return "pose: " + e;
  if (correction_iterations < 0 || correction_iterations > 10) {
    return "correction_iterations must be in 0..10, got " + std::to_string(correction_iterations);
  }
  return "";
}

struct VisionPipeline::Impl {
  PlanarTarget target;
  VisionOptions options;
  TargetDetector detector;
  PoseEstimator estimator;
  std::vector<Correspondence> measured;
  std::vector<double> radius;
  std::string options_problem;  // Validate(), once: the options do not change
  Impl(const PlanarTarget& t, const VisionOptions& o)
      : target(t),
        options(o),
        detector(t, o.detector),
        estimator(o.pose),
        options_problem(o.Validate()) {}
};

VisionPipeline::VisionPipeline(const PlanarTarget& target, const VisionOptions& options)
    : impl_(std::make_unique<Impl>(target, options)) {}
VisionPipeline::~VisionPipeline() = default;

VisionResult VisionPipeline::Estimate(const Image8& image, const PinholeCamera& camera,
                                      const Pose* prior) {
  Impl& m = *impl_;
  VisionResult r;
  if (!m.options_problem.empty()) {
    r.message = "invalid vision options: " + m.options_problem;
    return r;
  }
  r.detection = m.detector.Detect(image, camera, prior);
  const Detection& d = r.detection;
  if (d.status != Status::kOk) {
    r.status = d.status;
    r.message = d.message;
    return r;
  }
  m.measured = d.features;
  if (d.partial) m.measured.insert(m.measured.end(), d.markers.begin(), d.markers.end());
  m.radius.resize(m.measured.size());
  for (std::size_t i = 0; i < m.measured.size(); ++i) {
    const int k = m.measured[i].feature_index;
    const TargetFeature& f = k >= 0 ? m.target.features[k] : m.target.markers[-1 - k];
    m.radius[i] = f.kind == FeatureKind::kDisc ? f.radius_m : 0.0;
  }
  r.correspondences = m.measured;
  r.pose = m.estimator.Estimate(r.correspondences, camera, prior, d.partial);
  for (int it = 0; it < m.options.correction_iterations; ++it) {
    if (r.pose.status != Status::kOk && r.pose.status != Status::kAmbiguous) break;
    const Pose X = r.pose.X_CT;
    bool any = false;
    for (std::size_t i = 0; i < m.measured.size(); ++i) {
      if (m.radius[i] <= 0.0) continue;
      r.correspondences[i].uv =
          m.measured[i].uv - ImagedDiscCentreOffset(X, camera, m.measured[i].p_T, m.radius[i]);
      any = true;
    }
    if (!any) break;
    // The branch was chosen by the first estimate: refine from it.
    const PoseEstimate first = r.pose;
    r.pose = m.estimator.RefineFrom(r.correspondences, camera, X);
    if (r.pose.status == Status::kOk) {
      r.pose.status = first.status;  // keep kAmbiguous and the candidates of the first pass
      r.pose.message = first.message;
      r.pose.num_candidates = first.num_candidates;
      for (int k = 0; k < 2; ++k) {
        r.pose.candidates[k] = first.candidates[k];
        r.pose.candidate_chi2[k] = first.candidate_chi2[k];
      }
      r.pose.used_prior = first.used_prior;
      r.pose.prior_consistent = first.prior_consistent;
    }
  }
  r.status = r.pose.status;
  r.message = r.pose.message;
  if (d.partial) r.message = d.message + (r.message.empty() ? "" : "; " + r.message);
  if (d.by_convention) {
    r.message += std::string(r.message.empty() ? "" : "; ") +
                 "symmetric target assigned by convention (target +x towards image +u)";
  }
  r.X_CT = r.pose.X_CT;
  r.covariance = r.pose.covariance;
  r.rms_reprojection_px = r.pose.rms_reprojection_px;
  return r;
}

}  // namespace pulsevs::vision
