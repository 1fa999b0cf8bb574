#include "sim/run_scenario.h"

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "control/pbvs.h"
#include "core/error.h"
#include "io/file.h"
#include "io/camera_io.h"
#include "io/target_io.h"
#include "io/yaml_util.h"
#include "io/text.h"

namespace pulsevs::sim {
namespace {

const char* FrameStatusName(int code) { return ToString(static_cast<FrameStatus>(code)); }

// Prints "mode k/n  xx%" on stderr, in place.
class Progress final : public control::TickObserver {
 public:
  Progress(control::TickObserver* inner, std::string label, int total)
      : inner_(inner), label_(std::move(label)), total_(std::max(1, total)) {}
  void OnTick(const control::TickRecord& r) override {
    if (inner_) inner_->OnTick(r);
    if (r.index % 200 == 0 || r.index == total_) {
      std::fprintf(stderr, "\r%-12s %3d%%", label_.c_str(), 100 * r.index / total_);
      if (r.index >= total_) std::fprintf(stderr, "\n");
    }
  }

 private:
  control::TickObserver* inner_;
  std::string label_;
  int total_;
};

}  // namespace

std::string ResolveCameraPath(const std::string& s) {
  if (s.find('/') != std::string::npos || s.ends_with(".yaml") || s.ends_with(".yml")) return s;
  return io::AssetsRoot() + "/cameras/" + s + ".yaml";
}

VisionLoop* MakeVisionLoop(const ScenarioFile& sc, const std::string& out_dir,
                           control::ExperimentOptions* o, VisionLoopCache* cache,
                           std::unique_ptr<VisionLoop>* owned) {
  const VisionSettings& vs = *sc.vision;
  const io::TargetAsset ta = io::LoadTarget(vs.target);
  const std::string camera_path = ResolveCameraPath(vs.camera);
  const PinholeCamera cam = io::LoadCamera(camera_path);
  o->points_T = ta.target.Points();
  VisionLoopOptions lo;
  lo.formation.noise_sigma = vs.noise_sigma;
  lo.formation.blur_sigma_px = vs.blur_sigma_px;
  lo.formation.exposure = vs.exposure;
  lo.formation.contrast = vs.contrast;
  lo.formation.msaa_samples = vs.msaa;
  lo.drop_probability = vs.drop_probability;
  lo.seed = vs.seed;
  lo.dump_images_every = vs.dump_images_every;
  lo.dump_dir = out_dir + "/images";
  lo.occlude_feature = vs.occlude_feature;
  lo.occlude_from_s = vs.occlude_from_s;
  renderer::RendererOptions ro;
  ro.platform = renderer::ParseEglPlatform(vs.egl_platform);
  ro.background_gray = 0;
  // MSAA is a property of the framebuffer, so it is part of the key.
  const std::string key = ta.yaml_path + "|" + camera_path + "|" + vs.egl_platform + "|" +
                          std::to_string(vs.msaa);
  if (cache && cache->loop && cache->key == key) {
    cache->loop->Configure(lo, o->X_CsT());
    return cache->loop.get();
  }
  auto loop = std::make_unique<VisionLoop>(ta, cam, o->X_CsT(), lo, ro);
  if (cache) {
    cache->key = key;
    cache->loop = std::move(loop);
    return cache->loop.get();
  }
  *owned = std::move(loop);
  return owned->get();
}

RunOutcome RunScenario(const RunRequest& req) {
  ScenarioFile sc = req.scenario;
  control::ExperimentOptions& o = sc.options;
  if (!sc.paper_case && !sc.initial_pose) {
    throw InputError("run: no initial pose: give --case PHI_XF,PHI_YF,PHI_Z (degrees) or a "
                     "scenario with initial.paper_case or initial.pose");
  }
  std::unique_ptr<VisionLoop> owned;
  VisionLoop* loop = sc.vision ? MakeVisionLoop(sc, req.out_dir, &o, req.loops, &owned) : nullptr;
  const std::string problem = o.Validate();
  if (!problem.empty()) throw InputError("run: " + problem);

  RunOutcome out;
  out.X0 = InitialPose(sc);
  if (req.traces) {
    out.traces = std::make_shared<TraceSet>(o, loop ? &FrameStatusName : nullptr);
  }
  const auto start = std::chrono::steady_clock::now();
  control::ExperimentHooks hooks;
  std::string current;
  auto keep_frames = [&] {
    if (!loop || current.empty()) return;
    int out_of_view = 0;
    for (const FrameRecord& f : loop->frames()) out_of_view += f.in_view ? 0 : 1;
    out.frames_out_of_view[current] = out_of_view;
    if (req.traces) out.frames[current] = loop->frames();
  };
  if (loop) {
    hooks.source = [&](control::Modulation m) -> control::PoseSource* {
      keep_frames();
      current = control::ToString(m);
      // The same seed for every mode: the modulated runs and the gain-tuning run see the
      // same noise and drop sequences.
      loop->Reset(sc.vision->seed, current);
      return loop;
    };
  }
  std::vector<std::unique_ptr<Progress>> bars;
  int expected_ticks = 0;
  {
    // Run length for the progress bar only.
    const control::ErrorNorms e0 = control::ErrorNormsOf(out.X0);
    const control::GainTuning g = control::TuneGains(
        e0.translation_m, e0.rotation_rad,
        control::GainTuningOptions{o.lambda, o.e_final, o.time.ts, o.time.TicksPerPeriod(),
                                   o.quantization});
    expected_ticks = o.max_time_s > 0 ? static_cast<int>(std::llround(o.max_time_s / o.time.ts))
                                      : g.n_ticks;
  }
  if (req.traces || req.progress) {
    hooks.observer = [&](control::Modulation m) -> control::TickObserver* {
      control::TickObserver* inner = req.traces ? out.traces->For(m) : nullptr;
      if (!req.progress) return inner;
      bars.push_back(std::make_unique<Progress>(inner, control::ToString(m), expected_ticks));
      return bars.back().get();
    };
  }
  const double render0 = loop ? loop->render_seconds() : 0.0;
  const double vision0 = loop ? loop->vision_seconds() : 0.0;
  out.experiment = control::RunExperiment(o, out.X0, hooks);
  keep_frames();
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (const control::ModeRun& m : out.experiment.runs) {
    out.simulated_s += m.result.ticks * o.time.ts;
  }
  out.real_time_factor = out.wall_s > 0 ? out.simulated_s / out.wall_s : 0.0;
  if (loop) {
    out.gl_renderer = loop->gl_info().gl_renderer;
    out.render_s = loop->render_seconds() - render0;
    out.vision_s = loop->vision_seconds() - vision0;
    int worst = 0;
    for (const auto& [mode, n] : out.frames_out_of_view) worst = std::max(worst, n);
    if (worst > 0) {
      out.field_of_view_note = "features left the camera's field of view in up to " +
                               std::to_string(worst) + " frames of a run (frames_out_of_view)";
    }
  }
  return out;
}

void RunOutcome::WriteFiles(const std::string& dir) const {
  if (traces) traces->WriteAll(dir);
  for (const auto& [mode, frames_of_mode] : frames) {
    std::string csv =
        "frame,t,status,in_view,features,rms_px,tx,ty,tz,rx,ry,rz,est_tx,est_ty,est_tz,est_rx,"
        "est_ry,est_rz\n";
    auto field = [&csv](const std::string& v) {
      csv += ',';
      csv += v;
    };
    for (const FrameRecord& f : frames_of_mode) {
      csv += std::to_string(f.index);
      field(io::Num(f.t));
      field(ToString(f.status));
      field(f.in_view ? "1" : "0");
      field(std::to_string(f.features_detected));
      field(io::Num(f.rms_reprojection_px));
      const Eigen::Vector3d t = f.X_CsC_true.translation(), u = f.X_CsC_true.ThetaU();
      for (int k = 0; k < 3; ++k) field(io::Num(t[k]));
      for (int k = 0; k < 3; ++k) field(io::Num(u[k]));
      const bool valid = f.status == FrameStatus::kOk || f.status == FrameStatus::kAmbiguous;
      const Eigen::Vector3d et = f.X_CsC_estimate.translation(), eu = f.X_CsC_estimate.ThetaU();
      for (int k = 0; k < 3; ++k) field(valid ? io::Num(et[k]) : "");
      for (int k = 0; k < 3; ++k) field(valid ? io::Num(eu[k]) : "");
      csv += '\n';
    }
    io::WriteFileAtomic(dir + "/frames_" + mode + ".csv", csv);
  }
}

nlohmann::ordered_json VisionJson(const VisionSettings& v, const std::string& gl_renderer) {
  nlohmann::ordered_json j;
  j["target"] = v.target;
  j["camera"] = v.camera;
  j["noise_sigma"] = v.noise_sigma;
  j["blur_sigma_px"] = v.blur_sigma_px;
  j["exposure"] = v.exposure;
  j["contrast"] = v.contrast;
  j["msaa"] = v.msaa;
  j["drop_probability"] = v.drop_probability;
  j["seed"] = v.seed;
  j["dump_images_every"] = v.dump_images_every;
  j["egl_platform"] = v.egl_platform;
  if (v.occlude_feature >= 0) {
    j["occlude"] = {{"feature", v.occlude_feature}, {"from_s", v.occlude_from_s}};
  }
  j["gl_renderer"] = gl_renderer;
  return j;
}

}  // namespace pulsevs::sim
