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
  void Measure(const Detection& d);
  bool CorrectDiscCentres(const Pose& X, const PinholeCamera& camera,
                          std::vector<Correspondence>* c) const;
  void CorrectAndRefine(const PinholeCamera& camera, VisionResult* r);
};

namespace {

// What a successful refinement keeps of the first estimate: its status (kAmbiguous), its
// message, its candidates and its prior check.
void KeepFirstPass(const PoseEstimate& first, PoseEstimate* pose) {
  pose->status = first.status;
  pose->message = first.message;
  pose->num_candidates = first.num_candidates;
  for (int k = 0; k < 2; ++k) {
    pose->candidates[k] = first.candidates[k];
    pose->candidate_chi2[k] = first.candidate_chi2[k];
  }
  pose->used_prior = first.used_prior;
  pose->prior_consistent = first.prior_consistent;
}

// The result's status, message and pose from its last estimate and the detection.
void Conclude(const Detection& d, VisionResult* r) {
  r->status = r->pose.status;
  r->message = r->pose.message;
  if (d.partial) r->message = d.message + (r->message.empty() ? "" : "; " + r->message);
  if (d.by_convention) {
    r->message += std::string(r->message.empty() ? "" : "; ") +
                  "symmetric target assigned by convention (target +x towards image +u)";
  }
  r->X_CT = r->pose.X_CT;
  r->covariance = r->pose.covariance;
  r->rms_reprojection_px = r->pose.rms_reprojection_px;
}

}  // namespace

// The measured correspondences (the features, and the markers too when features are
// missing) and the radius of each (0: not a disc).
void VisionPipeline::Impl::Measure(const Detection& d) {
  measured = d.features;
  if (d.partial) measured.insert(measured.end(), d.markers.begin(), d.markers.end());
  radius.resize(measured.size());
  for (std::size_t i = 0; i < measured.size(); ++i) {
    const int k = measured[i].feature_index;
    const TargetFeature& f = k >= 0 ? target.features[k] : target.markers[-1 - k];
    radius[i] = f.kind == FeatureKind::kDisc ? f.radius_m : 0.0;
  }
}

// The disc centres of *c moved from the imaged ellipses' centres to the projected centres
// at X; false if there is no disc.
bool VisionPipeline::Impl::CorrectDiscCentres(const Pose& X, const PinholeCamera& camera,
                                              std::vector<Correspondence>* c) const {
  bool any = false;
  for (std::size_t i = 0; i < measured.size(); ++i) {
    if (radius[i] <= 0.0) continue;
    (*c)[i].uv = measured[i].uv - ImagedDiscCentreOffset(X, camera, measured[i].p_T, radius[i]);
    any = true;
  }
  return any;
}

// options.correction_iterations rounds of disc-centre correction, each refined from the
// previous estimate.
void VisionPipeline::Impl::CorrectAndRefine(const PinholeCamera& camera, VisionResult* r) {
  for (int it = 0; it < options.correction_iterations; ++it) {
    if (r->pose.status != Status::kOk && r->pose.status != Status::kAmbiguous) break;
    const Pose X = r->pose.X_CT;
    if (!CorrectDiscCentres(X, camera, &r->correspondences)) break;
    // The branch was chosen by the first estimate: refine from it.
    const PoseEstimate first = r->pose;
    r->pose = estimator.RefineFrom(r->correspondences, camera, X);
    if (r->pose.status == Status::kOk) KeepFirstPass(first, &r->pose);
  }
}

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
  m.Measure(d);
  r.correspondences = m.measured;
  r.pose = m.estimator.Estimate(r.correspondences, camera, prior, d.partial);
  m.CorrectAndRefine(camera, &r);
  Conclude(d, &r);
  return r;
}

}  // namespace pulsevs::vision
