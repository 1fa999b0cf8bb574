#include "sim/vision_loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "control/servo.h"
#include "core/error.h"
#include "core/random.h"
#include "io/png_io.h"
#include "renderer/projection.h"
#include "sim/annotate.h"
#include "sim/still_image.h"

namespace pulsevs::sim {

std::string VisionLoopOptions::Validate() const {
  if (occlude_feature < -1) {
    return "occlude.feature: expected a feature index >= 0 (or -1: none), got " +
           std::to_string(occlude_feature);
  }
  std::string key;
  const std::string p = settings::Problem(*this, &key);
  return p.empty() ? p : key + ": " + p;
}

namespace {

double Seconds(std::chrono::steady_clock::time_point a) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
}

// Decorrelated sub-seeds from one user seed: SplitMix64 output number `stream` + 1.
std::uint64_t SubSeed(std::uint64_t seed, std::uint64_t stream) {
  return SplitMix64(seed + kGoldenGamma * stream);
}

}  // namespace

VisionLoop::VisionLoop(const io::TargetAsset& asset, const PinholeCamera& camera, const Pose& X_CsT,
                       const VisionLoopOptions& options, const renderer::RendererOptions& ropt)
    : target_(asset.target),
      camera_(camera),
      X_CsT_(X_CsT),
      options_(options),
      renderer_([&] {
        renderer::RendererOptions r = ropt;
        r.formation = options.formation;
        return r;
      }()),
      pipeline_(asset.target) {
  CheckOptions(options);  // before the target is loaded
  LoadAsset(asset, &renderer_);
  Configure(options, X_CsT);
}

VisionLoop::~VisionLoop() = default;

void VisionLoop::CheckOptions(const VisionLoopOptions& options) const {
  const std::string problem = options.Validate();
  if (!problem.empty()) throw InputError("vision loop: " + problem);
  if (camera_.sensor && options.formation.noise_sigma > 0.0) {
    throw InputError(
        "vision loop: noise_sigma: the camera's sensor: section models the noise; "
        "expected 0, got " +
        settings::NumberText(options.formation.noise_sigma));
  }
  if (camera_.sensor && !(options.formation.exposure_time_s > 0.0)) {
    throw InputError(
        "vision loop: exposure_time_s: the camera's sensor: section counts photons over the "
        "exposure; expected > 0, got 0");
  }
  if (options.occlude_feature >= static_cast<int>(target_.features.size())) {
    throw InputError("vision loop: occlude.feature " + std::to_string(options.occlude_feature) +
                     " is not a feature of target '" + target_.name + "' (it has " +
                     std::to_string(target_.features.size()) + ")");
  }
}

void VisionLoop::Configure(const VisionLoopOptions& options, const Pose& X_CsT) {
  CheckOptions(options);
  options_ = options;
  X_CsT_ = X_CsT;
  filter_.reset();
  if (options.filter == FilterKind::kEkf) filter_.emplace(options.ekf, &frames_);
  estimator_camera_ = camera_;
  if (!options.estimate_lens) estimator_camera_.distortion.assign(camera_.distortion.size(), 0.0);
  points_Cs_.clear();
  for (const Eigen::Vector3d& p : target_.Points()) points_Cs_.push_back(X_CsT_ * p);
  Reset(options.seed, "run");
}

void VisionLoop::Reset(std::uint64_t seed, const std::string& run_name, bool keep_frame_rows) {
  renderer::ImageFormation f = options_.formation;
  f.seed = SubSeed(seed, 1);
  renderer_.SetFormation(f);
  rng_.seed(SubSeed(seed, 2));
  have_prior_ = false;
  run_name_ = run_name;
  frames_.Reset(keep_frame_rows, filter_.has_value());
  if (filter_) filter_->Reset();
  trail_.clear();
  motion_.clear();
}

void VisionLoop::Moved(double t, const Pose& X_CsC_true) {
  if (!Exposes()) return;
  motion_.push_back({t, X_CsC_true});
  // Keep what the next exposure may reach back to (a frame period is at most a second).
  const double reach = options_.exposure_offset_s + options_.formation.Span(camera_.height) + 1.0;
  while (motion_.size() > 2 && motion_[1].t < t - reach) motion_.pop_front();
}

Pose VisionLoop::TruePoseAt(double t) const {
  PULSEVS_CHECK(!motion_.empty());
  if (t <= motion_.front().t) return motion_.front().X_CsC;
  if (t >= motion_.back().t) return motion_.back().X_CsC;
  const auto after = std::upper_bound(motion_.begin(), motion_.end(), t,
                                      [](double x, const Sample& s) { return x < s.t; });
  const Sample& a = *(after - 1);
  const Sample& b = *after;
  const double f = (t - a.t) / (b.t - a.t);
  if (f <= 0.0) return a.X_CsC;
  const Vector6d xi = (a.X_CsC.inverse() * b.X_CsC).Log();
  return a.X_CsC * Pose::Exp(f * xi.head<3>(), f * xi.tail<3>(), 1.0);
}

control::Measurement VisionLoop::Measure(double t, const Pose& X_CsC_true) {
  FrameRecord f;
  f.index = static_cast<int>(frames_.size());
  f.t = t;
  f.X_CsC_true = X_CsC_true;
  control::Measurement m;
  m.t_capture = t;
  m.frame = f.index;
  // The drop decision is drawn for every frame, so drops do not shift the noise stream.
  const bool dropped =
      std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < options_.drop_probability;
  const Pose X_CT_true = X_CsC_true.inverse() * X_CsT_;
  for (const TargetFeature& tf : target_.features) {
    const Eigen::Vector3d p_C = X_CT_true * tf.p_TF_T;
    const double r_px = camera_.fx * tf.radius_m / std::max(p_C.z(), 1e-9);
    if (p_C.z() <= 0.0 || !camera_.InImage(camera_.ToPixel(ProjectNormalized(p_C)), r_px)) {
      f.in_view = false;
    }
  }
  auto t0 = std::chrono::steady_clock::now();
  RenderFrame(t, X_CT_true, &f, &m);
  if (options_.occlude_feature >= 0 && t >= options_.occlude_from_s - 1e-12) Occlude(X_CT_true);
  render_s_ += Seconds(t0);
  if (!first_frame_) first_frame_ = std::chrono::steady_clock::now();
  vision::VisionResult vr;
  if (dropped) {
    f.status = FrameStatus::kDropped;
  } else {
    t0 = std::chrono::steady_clock::now();
    vr = pipeline_.Estimate(image_, estimator_camera_, have_prior_ ? &prior_X_CT_ : nullptr);
    if (have_prior_ && vr.status != vision::Status::kOk) {
      // Re-acquire: the prior may have led the search astray; look at the whole image.
      vision::VisionResult fresh = pipeline_.Estimate(image_, estimator_camera_, nullptr);
      if (fresh.status == vision::Status::kOk) vr = std::move(fresh);
    }
    vision_s_ += Seconds(t0);
    f.status = FromVision(vr.status);
    f.features_detected = static_cast<int>(vr.detection.features.size());
    f.rms_reprojection_px = vr.rms_reprojection_px;
    // An ambiguous result is usable only if a pose was actually estimated (the pose-level
    // two-fold ambiguity); an ambiguous assignment of the features has no pose.
    const bool usable = vr.status == vision::Status::kOk ||
                        (vr.status == vision::Status::kAmbiguous && vr.pose.num_points >= 4 &&
                         vr.pose.status == vision::Status::kAmbiguous);
    if (!usable && vr.status == vision::Status::kAmbiguous) f.status = FrameStatus::kFailed;
    if (usable) Accept(vr, &f, &m);
  }
  m.status = static_cast<int>(f.status);
  if (options_.dump_images_every > 0 && f.index % options_.dump_images_every == 0) Dump(f, vr);
  frames_.Add(f);
  return m;
}

// A frame's estimate becomes the measurement, the next frame's prior and (with a filter) its
// covariance and bound inputs.
void VisionLoop::Accept(const vision::VisionResult& vr, FrameRecord* f, control::Measurement* m) {
  m->valid = true;
  m->X_CsC = X_CsT_ * vr.X_CT.inverse();
  f->X_CsC_estimate = m->X_CsC;
  if (filter_) {
    f->covariance = vision::CsCCovarianceFromEstimate(vr.X_CT, vr.covariance);
    if (!camera_.HasDistortion()) AddBoundInputs(vr, f);
  }
  prior_X_CT_ = vr.X_CT;
  have_prior_ = true;
  trail_.push_back(control::FeatureCentre(m->X_CsC, points_Cs_));
}

// The frame's centres against their true projections, and their unit-noise information about
// X_C*C's body error at the true pose: H_ε = H_δ (−A⁻¹) (pose_filter.h CsCErrorJacobian).
void VisionLoop::AddBoundInputs(const vision::VisionResult& vr, FrameRecord* f) const {
  const Pose X_CT = f->X_CsC_true.inverse() * X_CsT_;
  std::vector<Eigen::Vector3d> p_T;
  for (const vision::Correspondence& c : vr.correspondences) {
    if (c.feature_index < 0) continue;
    p_T.push_back(c.p_T);
    const Eigen::Vector2d uv = camera_.ToPixel(ProjectNormalized(X_CT * c.p_T));
    f->centre_sq_error_px2 += (c.uv - uv).squaredNorm();
  }
  f->centres = static_cast<int>(p_T.size());
  if (p_T.empty()) return;
  const Eigen::MatrixXd H = vision::ProjectionJacobian(p_T, camera_, X_CT);
  const vision::Matrix6d A_inv =
      2.0 * vision::Matrix6d::Identity() - vision::CsCErrorJacobian(X_CT);
  f->information = A_inv.transpose() * (H.transpose() * H) * A_inv;
}

void VisionLoop::Filter::Correct(double /*t*/, const control::Measurement& m) {
  const FrameRecord* f = log_->Waiting(m.frame);
  PULSEVS_CHECK(f != nullptr);
  const vision::FilterStep step =
      m.valid ? f_.Correct(m.t_capture, m.X_CsC, f->covariance) : f_.PriorAt(m.t_capture);
  log_->Received(m.frame, step);
}

// The image of the frame delivered at t: exposed over the window that ends at
// t − exposure_offset_s along the recorded motion (the measurement then carries the
// mid-window instant, the frame log the true pose then), or the instant image at t.
void VisionLoop::RenderFrame(double t, const Pose& X_CT_true, FrameRecord* f,
                             control::Measurement* m) {
  if (!Exposes() || motion_.empty()) {
    renderer_.Render(X_CT_true, camera_, &image_);
    return;
  }
  const double t_end = t - options_.exposure_offset_s;
  m->t_capture = t_end - 0.5 * options_.formation.Span(camera_.height);
  f->X_CsC_true = TruePoseAt(m->t_capture);
  // The recorded instants are where the motion may turn (pulse edges, ticks): knots there.
  breaks_.clear();
  const double t_start = t_end - options_.formation.Span(camera_.height);
  for (const Sample& s : motion_) {
    if (s.t > t_start && s.t < t_end) breaks_.push_back(s.t);
  }
  renderer_.RenderExposure([this](double s) { return TruePoseAt(s).inverse() * X_CsT_; }, t_end,
                           camera_, &image_, breaks_);
}

void VisionLoop::Occlude(const Pose& X_CT) {
  const TargetFeature& tf = target_.features[options_.occlude_feature];
  const renderer::ImageEllipse e =
      renderer::ImageOfCircle(X_CT, camera_, tf.p_TF_T, 1.6 * std::max(tf.radius_m, 0.004));
  if (!e.valid) return;
  const int r = static_cast<int>(std::ceil(e.axes.x())) + 1;
  const int u0 = std::max(0, static_cast<int>(e.centre.x()) - r);
  const int u1 = std::min(image_.width - 1, static_cast<int>(e.centre.x()) + r);
  const int v0 = std::max(0, static_cast<int>(e.centre.y()) - r);
  const int v1 = std::min(image_.height - 1, static_cast<int>(e.centre.y()) + r);
  for (int v = v0; v <= v1; ++v) {
    std::uint8_t* row = image_.row(v);
    for (int u = u0; u <= u1; ++u) {
      if (e.Contains(u, v)) row[u] = 255;
    }
  }
}

void VisionLoop::Dump(const FrameRecord& f, const vision::VisionResult& vr) {
  std::filesystem::create_directories(options_.dump_dir);
  Annotation a(image_);
  auto px = [&](const Eigen::Vector3d& p_C) { return camera_.ToPixel(ProjectNormalized(p_C)); };
  // Desired positions (green squares): the features at X_C*T.
  for (const Eigen::Vector3d& p : target_.Points()) a.Square(px(X_CsT_ * p), 5, {0, 200, 0});
  // Detected features (red crosses).
  for (const vision::Correspondence& c : vr.detection.features) a.Cross(c.uv, 6, {255, 0, 0});
  // The estimate reprojected (blue circles).
  if (f.status == FrameStatus::kOk || f.status == FrameStatus::kAmbiguous) {
    for (const Eigen::Vector3d& p : target_.Points()) a.Circle(px(vr.X_CT * p), 4, {0, 80, 255});
  }
  // Trail of the estimated centre p (yellow).
  for (std::size_t i = 1; i < trail_.size(); ++i) {
    a.Line(camera_.ToPixel(trail_[i - 1]), camera_.ToPixel(trail_[i]), {255, 220, 0});
  }
  char label[160];
  std::snprintf(label, sizeof label, "%s  frame %d  t=%.2f s  %s", run_name_.c_str(), f.index, f.t,
                NameOf(f.status));
  a.Text({8, 18}, label, {255, 140, 0});
  char name[128];
  std::snprintf(name, sizeof name, "/%s_%05d.png", run_name_.c_str(), f.index);
  dumps_.Submit(options_.dump_dir + name, a.image());
}

}  // namespace pulsevs::sim
