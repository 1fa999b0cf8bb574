#include "sim/run_scenario.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <limits>
#include <mutex>
#include <optional>

#include "control/pbvs.h"
#include "core/error.h"
#include "io/camera_io.h"
#include "io/file.h"
#include "io/target_io.h"
#include "io/text.h"
#include "io/yaml_util.h"
#include "renderer/renderer.h"
#include "sim/robot_plant.h"
#include "sim/robot_settings.h"
#include "sim/settings_json.h"

namespace pulsevs::sim {
namespace {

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

// The hunting of the last second of the run from the tick records (a limit cycle of
// stick-slip would show there): the peak-to-peak of each error norm over it and the number of
// its local maxima. (Each channel's convergence time is the run's own, RunResult.)
class TailHunting final : public control::TickObserver {
 public:
  explicit TailHunting(control::TickObserver* inner) : inner_(inner) {}
  void OnTick(const control::TickRecord& r) override {
    if (inner_) inner_->OnTick(r);
    const control::ErrorNorms e = control::ErrorNormsOf(r.X_CsC);
    tail_.push_back({r.t, e.translation_m, e.rotation_rad});
    while (!tail_.empty() && tail_.front()[0] < r.t - 1.0) tail_.pop_front();
  }
  // {peak-to-peak, local maxima} of error k (1 translation, 2 rotation) over the last second.
  std::pair<double, int> Hunting(int k) const {
    double lo = HUGE_VAL, hi = -HUGE_VAL;
    int peaks = 0;
    for (std::size_t i = 0; i < tail_.size(); ++i) {
      lo = std::min(lo, tail_[i][k]);
      hi = std::max(hi, tail_[i][k]);
      if (i > 0 && i + 1 < tail_.size() && tail_[i][k] > tail_[i - 1][k] &&
          tail_[i][k] >= tail_[i + 1][k]) {
        ++peaks;
      }
    }
    return {tail_.empty() ? 0.0 : hi - lo, peaks};
  }

 private:
  std::deque<std::array<double, 3>> tail_;  // (t, translation, rotation), the last second
  control::TickObserver* inner_;
};

// The robot of a scenario: one ArmModel shared by every run, one RobotPlant (one Arm) per
// run, and the per-channel convergence of each mode's run.
class RobotRig {
 public:
  RobotRig(const RobotSection& s, const control::ExperimentOptions& o)
      : model_(robot::ArmModel::Load(DescriptionFor(s))), options_(PlantOptionsFor(s, o.time.ts)) {
    RobotPlant probe(model_, options_);  // validates the options before anything runs
  }
  int dof() const { return model_->dof(); }
  std::function<control::Plant*(control::Modulation)> PlantHook() {
    return [this](control::Modulation) -> control::Plant* {
      plants_.push_back(std::make_unique<RobotPlant>(model_, options_));
      return plants_.back().get();
    };
  }
  // An observer for mode m that records its tail's hunting and forwards to inner.
  control::TickObserver* Track(std::map<std::string, std::unique_ptr<TailHunting>>* by_mode,
                               control::Modulation m, control::TickObserver* inner) const {
    auto& c = (*by_mode)[NameOf(m)];
    c = std::make_unique<TailHunting>(inner);
    return c.get();
  }

 private:
  std::shared_ptr<const robot::ArmModel> model_;
  RobotPlantOptions options_;
  std::vector<std::unique_ptr<RobotPlant>> plants_;
};

using ChannelsByMode = std::map<std::string, std::unique_ptr<TailHunting>>;

void AddRatio(const char* name, double robot, double free_flying,
              std::vector<std::pair<std::string, double>>* fields) {
  if (free_flying > 0.0 && std::isfinite(robot / free_flying)) {
    fields->emplace_back(name, robot / free_flying);
  }
}

// Adds to each robot run's summary its channels' convergence and the same mode run with the
// free-flying camera: ε and Δ, their ratios robot / free-flying (the arm's filtering),
// final errors and convergence times.
void AddComparison(const control::ExperimentResult& ff, const ChannelsByMode& robot_channels,
                   control::ExperimentResult* robot) {
  for (control::ModeRun& m : robot->runs) {
    const std::string mode = NameOf(m.mode);
    const control::ModeRun* f = ff.Find(m.mode);
    auto& fields = m.result.plant_summary;
    const TailHunting* rc = robot_channels.count(mode) ? robot_channels.at(mode).get() : nullptr;
    fields.emplace_back("convergence_time_translation_s", m.result.convergence_time_translation_s);
    fields.emplace_back("convergence_time_rotation_s", m.result.convergence_time_rotation_s);
    if (rc) {
      const auto [ptp_v, peaks_v] = rc->Hunting(1);
      const auto [ptp_w, peaks_w] = rc->Hunting(2);
      fields.emplace_back("tail_translation_ptp_m", ptp_v);
      fields.emplace_back("tail_translation_peaks", peaks_v);
      fields.emplace_back("tail_rotation_ptp_rad", ptp_w);
      fields.emplace_back("tail_rotation_peaks", peaks_w);
    }
    if (f == nullptr) continue;
    fields.emplace_back("free_flying_epsilon_table", f->ripple_table.epsilon);
    fields.emplace_back("free_flying_delta_table", f->ripple_table.delta);
    fields.emplace_back("free_flying_epsilon_literal", f->ripple_literal.epsilon);
    fields.emplace_back("free_flying_delta_literal", f->ripple_literal.delta);
    // A ratio only where the free-flying run has ripple to compare with (gain mode has none):
    // the summary never holds NaN.
    AddRatio("epsilon_table_ratio", m.ripple_table.epsilon, f->ripple_table.epsilon, &fields);
    AddRatio("delta_table_ratio", m.ripple_table.delta, f->ripple_table.delta, &fields);
    AddRatio("epsilon_literal_ratio", m.ripple_literal.epsilon, f->ripple_literal.epsilon, &fields);
    if (f->result.camera_band_rms_v >= 0.0) {
      fields.emplace_back("free_flying_camera_band_rms_v", f->result.camera_band_rms_v);
      fields.emplace_back("free_flying_camera_band_rms_w", f->result.camera_band_rms_w);
      AddRatio("camera_band_rms_v_ratio", m.result.camera_band_rms_v, f->result.camera_band_rms_v,
               &fields);
      AddRatio("camera_band_rms_w_ratio", m.result.camera_band_rms_w, f->result.camera_band_rms_w,
               &fields);
    }
    const control::ErrorNorms e = control::ErrorNormsOf(f->result.X_CsC_final);
    fields.emplace_back("free_flying_final_translation_error_m", e.translation_m);
    fields.emplace_back("free_flying_final_rotation_error_rad", e.rotation_rad);
    fields.emplace_back("free_flying_convergence_time_s", f->result.convergence_time_s);
    fields.emplace_back("free_flying_convergence_time_translation_s",
                        f->result.convergence_time_translation_s);
    fields.emplace_back("free_flying_convergence_time_rotation_s",
                        f->result.convergence_time_rotation_s);
  }
}

// The same experiment with the free-flying camera (same source and seeds, no outputs).
control::ExperimentResult RunFreeFlying(const ScenarioFile& sc, const Pose& X0, VisionLoop* loop) {
  control::ExperimentHooks hooks;
  if (loop) {
    hooks.source = [&](control::Modulation m) -> control::PoseSource* {
      loop->Reset(sc.vision->loop.seed, NameOf(m));
      return loop;
    };
  }
  return control::RunExperiment(sc.options, X0, hooks);
}

// Run length for the progress bar only.
int ExpectedTicks(const control::ExperimentOptions& o, const Pose& X0) {
  const control::ErrorNorms e0 = control::ErrorNormsOf(X0);
  const control::GainTuning g =
      control::TuneGains(e0.translation_m, e0.rotation_rad,
                         control::GainTuningOptions{o.lambda, o.e_final, o.time.ts,
                                                    o.time.TicksPerPeriod(), o.quantization});
  return o.max_time_s > 0 ? static_cast<int>(std::llround(o.max_time_s / o.time.ts)) : g.n_ticks;
}

}  // namespace

std::string ResolveCameraPath(const std::string& s) {
  if (s.find('/') != std::string::npos || s.ends_with(".yaml") || s.ends_with(".yml")) return s;
  return io::AssetsRoot() + "/cameras/" + s + ".yaml";
}

VisionLoop* MakeVisionLoop(const ScenarioFile& sc, const std::string& out_dir,
                           control::ExperimentOptions* o, VisionLoopCache* cache,
                           std::unique_ptr<VisionLoop>* owned) {
  const VisionSection& vs = *sc.vision;
  const io::TargetAsset ta = io::LoadTarget(vs.target);
  const std::string camera_path = ResolveCameraPath(vs.camera);
  const PinholeCamera cam = io::LoadCamera(camera_path);
  o->points_T = ta.target.Points();
  o->feature_radii_m.clear();
  for (const TargetFeature& f : ta.target.features) o->feature_radii_m.push_back(f.radius_m);
  o->plate_symmetries = ta.target.SymmetryPoses();  // the goal's twins (symmetric targets)
  VisionLoopOptions lo = vs.loop;
  lo.dump_dir = out_dir + "/images";
  renderer::RendererOptions ro;
  ro.platform = vs.egl_platform;
  ro.background_gray = 0;
  // MSAA is a property of the framebuffer, so it is part of the key.
  const std::string key = ta.yaml_path + "|" + camera_path + "|" + NameOf(vs.egl_platform) + "|" +
                          std::to_string(vs.loop.formation.msaa_samples);
  if (cache && cache->loop && cache->key == key) {
    cache->loop->Configure(lo, o->X_CsT());
    return cache->loop.get();
  }
  auto loop = std::make_unique<VisionLoop>(ta, cam, o->X_CsT(), lo, ro);
  // A limit of this GL, known only once its context exists: named by the files and keys.
  if (const int max = loop->gl_info().max_renderbuffer_size;
      max > 0 && std::max(cam.width, cam.height) > max) {
    throw InputError(sc.path + ": vision.camera: " + camera_path + ": image " +
                     std::to_string(cam.width) + " x " + std::to_string(cam.height) +
                     " exceeds this GL's largest image side, GL_MAX_RENDERBUFFER_SIZE " +
                     std::to_string(max) + " (" + loop->gl_info().gl_renderer + ")");
  }
  if (cache) {
    cache->key = key;
    cache->loop = std::move(loop);
    return cache->loop.get();
  }
  *owned = std::move(loop);
  return owned->get();
}

namespace {

void RequireInitialPose(const ScenarioFile& sc) {
  if (!sc.paper_case && !sc.initial_pose) {
    throw InputError(
        "run: no initial pose: give --case PHI_XF,PHI_YF,PHI_Z (degrees) or a "
        "scenario with initial.paper_case or initial.pose");
  }
}

// A real camera's pose-error fields join each mode's summary fields.
void AddCameraSummary(RunOutcome* out) {
  for (control::ModeRun& m : out->experiment.runs) {
    const auto it = out->camera_summary.find(NameOf(m.mode));
    if (it == out->camera_summary.end()) continue;
    m.result.plant_summary.insert(m.result.plant_summary.end(), it->second.begin(),
                                  it->second.end());
  }
}

// Each mode's frame log (and its count of frames out of view), kept when the next mode's
// run starts and after the last.
struct FrameKeeper {
  VisionLoop* loop;
  bool traces;
  RunOutcome* out;
  std::string current;

  void Keep() {
    if (!loop || current.empty()) return;
    out->frames_out_of_view[current] = loop->frames().out_of_view();
    if (loop->ReportsPoseErrors()) out->camera_summary[current] = loop->frames().PoseErrorFields();
    if (loop->Filters()) {
      auto& fields = out->camera_summary[current];
      if (!loop->ReportsPoseErrors()) fields = loop->frames().PoseErrorFields();
      const auto ff = loop->frames().FilterFields();
      fields.insert(fields.end(), ff.begin(), ff.end());
    }
    if (traces) out->frames[current] = loop->frames().TakeRows();
  }
  // The same seed for every mode: the modulated runs and the gain-tuning run see the same
  // noise and drop sequences.
  control::PoseSource* Start(control::Modulation m, std::uint64_t seed) {
    Keep();
    current = NameOf(m);
    loop->Reset(seed, current, traces);
    return loop;
  }
};

// The vision loop's share of the run: renderer, times, and features out of view.
void AddLoopFigures(const VisionLoop& loop, double render0, double vision0, RunOutcome* out) {
  out->gl_renderer = loop.gl_info().gl_renderer;
  out->render_s = loop.render_seconds() - render0;
  out->first_frame = loop.first_frame_time();
  out->vision_s = loop.vision_seconds() - vision0;
  int worst = 0;
  for (const auto& [mode, n] : out->frames_out_of_view) worst = std::max(worst, n);
  if (worst > 0) {
    out->field_of_view_note = "features left the camera's field of view in up to " +
                              std::to_string(worst) + " frames of a run (frames_out_of_view)";
  }
}

// The camera whose image bounds the features (control.visibility_camera, else the vision
// section's, else the default 640x480), when a strategy needs one or images are formed.
void ResolveVisibilityCamera(const ScenarioFile& sc, control::ExperimentOptions* o) {
  const std::string& name = o->visibility.camera;
  if (name.empty() && !sc.vision && o->visibility.strategy == control::Visibility::kNone) return;
  const std::string which = !name.empty() ? name
                            : sc.vision   ? sc.vision->camera
                                          : "default-640x480";
  const std::string path = ResolveCameraPath(which);
  if (name.empty()) {
    o->camera = io::LoadCamera(path);  // the vision section's, named as its own
    return;
  }
  try {
    o->camera = io::LoadCamera(path);
  } catch (const InputError& e) {
    throw InputError(sc.path + ": control.visibility_camera: " + e.what());
  }
}

}  // namespace

namespace {

struct ProcessLoop {
  std::mutex in_use;
  VisionLoopCache cache;
};

// Never destroyed: no EGL teardown at the process's exit.
ProcessLoop& TheProcessLoop() {
  static ProcessLoop* const loop = [] {
    auto* l = new ProcessLoop;
    renderer::RegisterIdleRelease([l] {
      std::unique_lock<std::mutex> idle(l->in_use, std::try_to_lock);
      if (idle.owns_lock()) l->cache.loop.reset();
    });
    return l;
  }();
  return *loop;
}

}  // namespace

SharedVisionLoop::SharedVisionLoop() : lease_(TheProcessLoop().in_use, std::try_to_lock) {
  if (lease_.owns_lock()) cache_ = &TheProcessLoop().cache;
}

SharedVisionLoop::~SharedVisionLoop() {
  if (cache_ != nullptr && cache_->loop) cache_->loop->ReleaseFromThread();
}

RunOutcome RunScenario(const RunRequest& req) {
  ScenarioFile sc = req.scenario;
  control::ExperimentOptions& o = sc.options;
  o.measure_camera_band = true;  // summary.json: camera_band_rms_v, camera_band_rms_w
  RequireInitialPose(sc);
  ResolveVisibilityCamera(sc, &o);
  std::unique_ptr<VisionLoop> owned;
  VisionLoop* loop = sc.vision ? MakeVisionLoop(sc, req.out_dir, &o, req.loops, &owned) : nullptr;
  const std::string problem = o.Validate();
  if (!problem.empty()) throw InputError("run: " + problem);

  RunOutcome out;
  out.X0 = InitialPose(sc);
  std::optional<RobotRig> rig;
  if (sc.robot) rig.emplace(*sc.robot, o);
  if (req.traces) {
    out.traces = std::make_shared<TraceSet>(
        o, loop ? EnumNamesByValue<FrameStatus>() : std::vector<std::string>{},
        rig ? RobotTraceColumns(rig->dof()) : std::vector<std::string>{});
  }
  const auto start = std::chrono::steady_clock::now();
  control::ExperimentHooks hooks;
  FrameKeeper frames{loop, req.traces, &out, {}};
  if (loop) {
    hooks.source = [&](control::Modulation m) -> control::PoseSource* {
      return frames.Start(m, sc.vision->loop.seed);
    };
  }
  std::vector<std::unique_ptr<Progress>> bars;
  const int expected_ticks = ExpectedTicks(o, out.X0);
  ChannelsByMode robot_channels;
  if (rig) hooks.plant = rig->PlantHook();
  if (req.traces || req.progress || rig) {
    hooks.observer = [&](control::Modulation m) -> control::TickObserver* {
      control::TickObserver* inner = req.traces ? out.traces->For(m) : nullptr;
      if (rig) inner = rig->Track(&robot_channels, m, inner);
      if (!req.progress) return inner;
      return bars.emplace_back(std::make_unique<Progress>(inner, NameOf(m), expected_ticks)).get();
    };
  }
  const double render0 = loop ? loop->render_seconds() : 0.0;
  const double vision0 = loop ? loop->vision_seconds() : 0.0;
  out.experiment = control::RunExperiment(o, out.X0, hooks);
  frames.Keep();
  AddCameraSummary(&out);
  if (rig) {
    const control::ExperimentResult ff = RunFreeFlying(sc, out.X0, loop);
    AddComparison(ff, robot_channels, &out.experiment);
  }
  if (loop) loop->FlushDumps();  // the images are outputs of the run: on disk before it ends
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (const control::ModeRun& m : out.experiment.runs) {
    out.simulated_s += m.result.ticks * o.time.ts;
  }
  out.real_time_factor = out.wall_s > 0 ? out.simulated_s / out.wall_s : 0.0;
  if (loop) AddLoopFigures(*loop, render0, vision0, &out);
  out.frames_filtered = loop && loop->Filters();
  return out;
}

void RunOutcome::WriteFiles(const std::string& dir) const {
  if (traces) traces->WriteAll(dir);
  for (const auto& [mode, rows] : frames) {
    io::AtomicFile f(dir + "/frames_" + mode + ".csv");
    rows->WriteCsv(&f);
    f.Commit();
  }
}

nlohmann::ordered_json VisionJson(const VisionSection& v, const std::string& gl_renderer) {
  nlohmann::ordered_json j = SettingsJson(v);
  j["gl_renderer"] = gl_renderer;
  return j;
}

nlohmann::ordered_json SummaryJson(const ScenarioFile& sc, const RunOutcome& r) {
  nlohmann::ordered_json j = SummaryInputs(sc, r.X0);
  if (sc.vision) j["inputs"]["vision"] = VisionJson(*sc.vision, r.gl_renderer);
  j["tuning"] = TuningJson(r.experiment.tuning);
  j["modes"] = nlohmann::ordered_json::object();
  for (const control::ModeRun& m : r.experiment.runs) {
    j["modes"][NameOf(m.mode)] = ModeJson(m, r.experiment.has_estimates);
  }
  if (r.field_of_view_note.size()) j["field_of_view"] = r.field_of_view_note;
  return j;
}

namespace {

// Measured now: launch -> every output on disk.
ProcessTiming MeasureProcessTiming(const RunOutcome& r,
                                   std::chrono::steady_clock::time_point launch) {
  const auto since_launch = [launch](std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(t - launch).count();
  };
  ProcessTiming pt;
  pt.process_s = since_launch(std::chrono::steady_clock::now());
  if (r.first_frame) pt.first_frame_s = since_launch(*r.first_frame);
  pt.real_time_factor = pt.process_s > 0 ? r.simulated_s / pt.process_s : 0.0;
  return pt;
}

void AddTimings(const RunOutcome& r, const ProcessTiming& pt, nlohmann::ordered_json* j) {
  (*j)["wall_time_s"] = r.wall_s;
  (*j)["real_time_factor"] = r.real_time_factor;
  (*j)["process_time_s"] = pt.process_s;
  (*j)["process_real_time_factor"] = pt.real_time_factor;
  if (pt.first_frame_s) (*j)["first_frame_after_launch_s"] = *pt.first_frame_s;
}

}  // namespace

ProcessTiming WriteRunOutputs(const ScenarioFile& sc, const RunOutcome& r, io::OutputSet* out,
                              std::chrono::steady_clock::time_point launch, bool timings) {
  nlohmann::ordered_json j = SummaryJson(sc, r);
  r.WriteFiles(out->staging());
  const ProcessTiming pt = MeasureProcessTiming(r, launch);
  if (timings) AddTimings(r, pt, &j);
  io::WriteFileAtomic(out->Path("summary.json"), j.dump(2) + "\n");
  out->Commit();  // the images, traces, frames and summary.json appear together
  return pt;
}

}  // namespace pulsevs::sim
