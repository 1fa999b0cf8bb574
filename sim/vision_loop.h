#pragma once
// The closed loop through images: every capture instant the renderer draws the target at
// the true pose (plus the configured image formation), vision detects it and estimates the
// pose with the previous estimate as its prior, and the controller consumes the estimate.
//
//   X_CT (true) = X_C*C⁻¹ · X_C*T,   X_C*C (estimate) = X_C*T · X_CT(estimate)⁻¹.
//
// Exposure (renderer/image_formation.h): the frame delivered at the capture instant t is
// exposed over a window that ends at t_end = t − exposure_offset_s and starts Span(H) before
// it (exposure time, plus the rolling readout); the image integrates the true motion over
// that window, recorded from the servo loop's Moved() calls (before t = 0 the camera is at
// rest). The measurement carries the mid-window instant, t_end − Span/2, and the frame log's
// true pose is the one at that instant. With no exposure every image is the instant one at t.
//
// Frames can be dropped at random (seeded); a frame whose features are lost or whose pose
// fails is an invalid measurement, handled by the lost policy of the controller. Every
// frame is logged (status, estimate) and, optionally, dumped as an annotated PNG.
#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "control/servo.h"
#include "core/camera.h"
#include "core/enum_names.h"
#include "core/image.h"
#include "core/pose.h"
#include "core/settings.h"
#include "core/target.h"
#include "io/png_io.h"
#include "io/target_io.h"
#include "renderer/renderer.h"
#include "sim/frame_log.h"
#include "vision/pipeline.h"
#include "vision/pose_filter.h"

namespace pulsevs::sim {

// What the controller is given between and at frames: the last frame's estimate (with the
// control section's pose_refresh), or a multirate EKF on SE(3) (vision/pose_filter.h).
enum class FilterKind { kNone, kEkf };
constexpr auto EnumNames(FilterKind) {
  return std::to_array<EnumName<FilterKind>>(
      {{FilterKind::kNone, "none"}, {FilterKind::kEkf, "ekf"}});
}

struct VisionLoopOptions {
  renderer::ImageFormation formation;  // noise σ, blur, brightness, contrast, shutter, MSAA, seed
  double drop_probability = 0.0;       // each frame independently, [0, 1)
  std::uint64_t seed = 1;              // seeds noise and drops (one stream per run)
  int dump_images_every = 0;           // 0 = none; else every k-th frame as a PNG
  std::string dump_dir;                // where dumped frames go (created on demand)
  // A simulated occluder: from t = occlude_from_s on, feature `occlude_feature` (index
  // into the target's features; −1 = none) is covered by a white patch 1.6 times its
  // radius, painted on the rendered image before detection.
  int occlude_feature = -1;
  double occlude_from_s = 0.0;
  // The exposure window ends this long before the frame instant (≥ 0: an image never sees
  // motion after its measurement is delivered): shifts the exposure against the pulses.
  double exposure_offset_s = 0.0;
  // Estimate with the camera's lens calibration; false: the estimator takes the camera for
  // a pinhole with the same intrinsics (a lens left uncalibrated).
  bool estimate_lens = true;
  // Add the pose-error fields to each mode's summary (always, for a real camera).
  bool report_pose_errors = false;
  FilterKind filter = FilterKind::kNone;
  vision::PoseFilterOptions ekf;  // with filter: ekf
  // "" or "<key>: <what was expected>" (the definitions below).
  std::string Validate() const;

  // The keys of a scenario's `vision:` section that these options hold (core/settings.h).
  template <class Archive>
  void Serialize(Archive* a) {
    formation.Serialize(a);
    SerializeFrames(a);
    SerializeOcclusion(a);
  }
  template <class Archive>
  void SerializeFrames(Archive* a) {
    using settings::Setting;
    a->Visit(Setting("drop_probability", &drop_probability)
                 .Min(0)
                 .Below(1)
                 .Doc("each frame is dropped independently with this probability"));
    a->Visit(Setting("seed", &seed)
                 .Min(0)
                 .Max(2147483647)
                 .Expect("a non-negative integer")
                 .Doc("seeds the image noise and the drops (one stream per run)"));
    a->Visit(Setting("exposure_offset_s", &exposure_offset_s)
                 .EchoUnless(0.0)
                 .Min(0)
                 .Max(1)
                 .Unit("s")
                 .Doc("the exposure ends this long before the frame instant (shifts the window "
                      "against the pulses; the image never sees motion after its delivery)"));
    a->Visit(Setting("estimate_lens", &estimate_lens)
                 .EchoUnless(true)
                 .Doc("estimate with the camera's lens calibration; false: as if the lens were a "
                      "pinhole of the same intrinsics"));
    a->Visit(Setting("report_pose_errors", &report_pose_errors)
                 .EchoUnless(false)
                 .Doc("add pose_error_rms_m, pose_error_rms_rad and pose_bias_m (the estimates "
                      "against the true pose at each measurement's instant) to each mode's "
                      "summary; always on for an exposure, a rolling shutter, a lens or a "
                      "sensor"));
    a->Visit(Setting("filter", &filter)
                 .EchoUnless(FilterKind::kNone)
                 .Doc("none: the controller takes each frame's estimate (control.pose_refresh); "
                      "ekf: a multirate EKF on SE(3) predicted every piece of motion and corrected "
                      "with each frame's pose and covariance (pose_refresh hold or predict), "
                      "its covariances in frames_<mode>.csv and filter_* summary fields"));
    a->Section(
        "ekf", "the pose filter (vision.filter: ekf)", [&](auto* s) { ekf.Serialize(s); },
        filter == FilterKind::kEkf);
    a->Visit(Setting("dump_images_every", &dump_images_every)
                 .Min(0)
                 .Max(2147483647)
                 .Unit("frames")
                 .Doc("write every k-th frame as an annotated PNG; 0 = none"));
  }
  template <class Archive>
  void SerializeOcclusion(Archive* a) {
    using settings::Setting;
    a->Section(
        "occlude", "a white patch over one feature from a time on (absent: none)",
        [&](auto* s) {
          s->Visit(Setting("feature", &occlude_feature)
                       .Min(0)
                       .Max(2147483647)
                       .Required()
                       .Expect("a feature index >= 0")
                       .Doc("the covered feature's index"));
          s->Visit(
              Setting("from_s", &occlude_from_s).Min(0).Unit("s").Doc("covered from this time on"));
        },
        occlude_feature >= 0);
  }
};

// Owns one EGL renderer and one vision pipeline (one per worker thread) and serves as the
// controller's pose source. Reset() starts a new run with its own seed.
class VisionLoop final : public control::PoseSource {
 public:
  // Loads the target asset (mesh and print: analytic discs or texture) into a new EGL renderer.
  VisionLoop(const io::TargetAsset& asset, const PinholeCamera& camera, const Pose& X_CsT,
             const VisionLoopOptions& options, const renderer::RendererOptions& ropt = {});
  ~VisionLoop() override;

  // New image-formation, drop, dump and occlusion settings and desired pose for the same
  // target and camera, keeping the EGL context and the loaded print (a sweep's worker
  // reuses one loop for all its runs). Throws InputError on invalid options.
  void Configure(const VisionLoopOptions& options, const Pose& X_CsT);
  // Starts a run: reseeds noise and drops, forgets the prior and the frame log, and names
  // the run (the prefix of dumped image files); `keep_frame_rows`: the log spools
  // frames_<mode>.csv's rows (FrameLog::TakeRows).
  void Reset(std::uint64_t seed, const std::string& run_name, bool keep_frame_rows = false);
  control::Measurement Measure(double t, const Pose& X_CsC_true) override;
  void Moved(double t, const Pose& X_CsC_true) override;
  // The EKF with vision.filter: ekf (reset with each run), else null.
  control::PoseFilter* filter() override { return filter_ ? &*filter_ : nullptr; }
  bool Filters() const { return filter_.has_value(); }
  // The true pose at t from the motion recorded since Reset (geodesic between the recorded
  // instants: exact for the free-flying camera, whose pieces have constant body twists).
  Pose TruePoseAt(double t) const;

  // The run's frames: counts, pose-error sums, the last frame and the spooled rows.
  FrameLog& frames() { return frames_; }
  const FrameLog& frames() const { return frames_; }
  // Whether the camera is more than the ideal instant pinhole: an exposure window, a rolling
  // shutter, a lens or a sensor model (the run's summary then has pose-error fields).
  bool RealCamera() const { return Exposes() || camera_.HasDistortion() || camera_.sensor; }
  bool ReportsPoseErrors() const { return RealCamera() || options_.report_pose_errors; }
  // Waits until every dumped image is on disk (they are encoded and written on a worker
  // thread, off the loop's path); rethrows the first failure to write one.
  void FlushDumps() { dumps_.Flush(); }
  const renderer::GlInfo& gl_info() const { return renderer_.info(); }
  // Lets another thread run this loop next (renderer::Renderer::ReleaseFromThread).
  void ReleaseFromThread() { renderer_.ReleaseFromThread(); }
  // Seconds spent rendering and in vision since construction (for the benchmark).
  double render_seconds() const { return render_s_; }
  double vision_seconds() const { return vision_s_; }
  // When this loop's first frame was rendered (nullopt before): the end of a run's set-up.
  std::optional<std::chrono::steady_clock::time_point> first_frame_time() const {
    return first_frame_;
  }

 private:
  // Throws InputError on invalid options (Validate) or an occluded feature out of range.
  void CheckOptions(const VisionLoopOptions& options) const;
  void Dump(const FrameRecord& f, const vision::VisionResult& vr);
  void RenderFrame(double t, const Pose& X_CT_true, FrameRecord* f, control::Measurement* m);
  // Whether an image depends on the motion before its frame instant.
  bool Exposes() const {
    return options_.formation.Timed(camera_.height) || options_.exposure_offset_s > 0.0;
  }
  void Occlude(const Pose& X_CT);
  void Accept(const vision::VisionResult& vr, FrameRecord* f, control::Measurement* m);
  void AddBoundInputs(const vision::VisionResult& vr, FrameRecord* f) const;

  // The loop's side of the filter: vision::PoseFilter fed by the servo loop, each received
  // frame's outcome to the frame log.
  class Filter final : public control::PoseFilter {
   public:
    Filter(const vision::PoseFilterOptions& o, FrameLog* log) : f_(o), log_(log) {}
    void Reset() { f_.Reset(); }
    void Predict(double t, const Pose& delta) override { f_.Predict(t, delta); }
    void Correct(double t, const control::Measurement& m) override;
    bool HasEstimate() const override { return f_.initialised(); }
    const Pose& Estimate() const override { return f_.X(); }
    bool UsesSensedMotion() const override {
      return f_.options().motion == vision::FilterMotion::kSensed;
    }

   private:
    vision::PoseFilter f_;
    FrameLog* log_;
  };
  std::optional<Filter> filter_;

  PlanarTarget target_;
  std::vector<Eigen::Vector3d> points_Cs_;  // target features in C*
  PinholeCamera camera_;
  PinholeCamera estimator_camera_;  // camera_, less its lens without estimate_lens
  Pose X_CsT_;
  VisionLoopOptions options_;
  renderer::Renderer renderer_;
  vision::VisionPipeline pipeline_;
  Image8 image_;
  std::mt19937_64 rng_;
  bool have_prior_ = false;
  Pose prior_X_CT_;
  std::string run_name_;
  FrameLog frames_;
  struct Sample {
    double t;
    Pose X_CsC;
  };
  std::deque<Sample> motion_;           // the true motion, as far back as an exposure reaches
  std::vector<double> breaks_;          // the recorded instants, for the renderer's knots
  std::vector<Eigen::Vector2d> trail_;  // estimated centre p, for the dumps
  io::BackgroundPngWriter dumps_;
  std::optional<std::chrono::steady_clock::time_point> first_frame_;
  double render_s_ = 0.0, vision_s_ = 0.0;
};

}  // namespace pulsevs::sim
