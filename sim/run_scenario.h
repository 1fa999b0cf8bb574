#pragma once
// Runs one scenario (all its modes), ideal or through rendered images, and keeps what the
// outputs need. Shared by `pulsevs run`, `pulsevs sweep` and `pulsevs bench loop`.
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "control/experiment.h"
#include "control/pbvs.h"
#include "io/output_set.h"
#include "sim/run_output.h"
#include "sim/scenario.h"
#include "sim/vision_loop.h"

namespace pulsevs::sim {

// One worker's vision loop, kept between runs that use the same target, camera and EGL
// platform (creating a context and loading a texture costs about 0.2 s).
struct VisionLoopCache {
  std::string key;
  std::unique_ptr<VisionLoop> loop;
};

// The process's one shared vision loop, for runs that are not a study's (the Python
// module's: the EGL context and the loaded target kept from one run to the next), lent to
// one run at a time: cache() is null while another run holds it (that run then makes its
// own loop). When the lease ends the loop's context is released from the thread, so that
// the next run may come from any thread. A worker pool about to fork drops the loop when
// nobody holds it (renderer::ReleaseIdleDisplays); the next run makes it again.
class SharedVisionLoop {
 public:
  SharedVisionLoop();
  ~SharedVisionLoop();
  SharedVisionLoop(const SharedVisionLoop&) = delete;
  SharedVisionLoop& operator=(const SharedVisionLoop&) = delete;
  VisionLoopCache* cache() const { return cache_; }

 private:
  std::unique_lock<std::mutex> lease_;
  VisionLoopCache* cache_ = nullptr;
};

struct RunRequest {
  ScenarioFile scenario;
  std::string out_dir;               // image dumps go to out_dir/images (a staging folder)
  bool traces = true;                // keep per-tick traces and per-frame logs
  bool progress = false;             // a progress line on stderr
  VisionLoopCache* loops = nullptr;  // optional: reuse this worker's loop
};

struct RunOutcome {
  control::ExperimentResult experiment;
  Pose X0;
  double wall_s = 0.0, simulated_s = 0.0, real_time_factor = 0.0;
  double render_s = 0.0, vision_s = 0.0;
  // When the first frame was rendered (vision runs; nullopt otherwise).
  std::optional<std::chrono::steady_clock::time_point> first_frame;
  std::string gl_renderer;         // vision runs
  std::string field_of_view_note;  // set when true features left the image
  // frames_<mode>.csv's rows per mode (vision runs with traces).
  std::map<std::string, std::shared_ptr<io::NumericTable>> frames;
  bool frames_filtered = false;  // frames_<mode>.csv has the filter's columns
  std::map<std::string, int> frames_out_of_view;
  // A real camera's (exposure, rolling shutter, lens or sensor) pose-error fields per mode,
  // added to the mode's summary (PoseErrorFields in run_scenario.cc).
  std::map<std::string, std::vector<std::pair<std::string, double>>> camera_summary;
  std::shared_ptr<TraceSet> traces;

  // trace_<mode>.csv and, for vision runs, frames_<mode>.csv.
  void WriteFiles(const std::string& dir) const;
};

// Resolves a camera name (assets/cameras/<name>.yaml) or path.
std::string ResolveCameraPath(const std::string& name_or_path);

// Validates and loads every input (target, camera, robot) before anything is run or written;
// throws InputError on bad input and renderer::RendererError when no EGL context exists.
// With a robot section every run's plant is a RobotPlant (one ArmModel, one Arm per run) and
// the experiment is run again with the free-flying camera; each robot run's
// result.plant_summary then holds the plant's fields, the per-channel convergence times
// (convergence_time_translation_s, convergence_time_rotation_s) and the free-flying run's
// free_flying_* figures with the ratios robot / free-flying (*_ratio; absent where the free-flying
// run has no ripple).
RunOutcome RunScenario(const RunRequest& request);

// A VisionLoop for the scenario's vision section (one per worker thread). Sets
// options->points_T to the target's features. With a cache, a loop for the same target,
// camera and platform is reconfigured instead of created; the returned pointer is then
// owned by the cache (and `owned` stays empty).
VisionLoop* MakeVisionLoop(const ScenarioFile& sc, const std::string& out_dir,
                           control::ExperimentOptions* options, VisionLoopCache* cache,
                           std::unique_ptr<VisionLoop>* owned);

// summary.json of a run without the timings: the inputs (their echo), the tuning, every mode.
nlohmann::ordered_json SummaryJson(const ScenarioFile& sc, const RunOutcome& r);

// Whole-process timing, from the launch of the process to the outputs written.
struct ProcessTiming {
  double process_s = 0.0;               // launch -> every output on disk
  std::optional<double> first_frame_s;  // launch -> first rendered frame (vision runs)
  double real_time_factor = 0.0;
};

// A run's outputs, committed as one set (io/output_set.h) in out->dir(): traces and frames,
// then summary.json, with the timings measured from `launch` unless `timings` is false (a
// reproducible summary), beside the images the run dumped into out->staging()/images (give
// RunRequest::out_dir = out->staging()). Files of the folder's previous set that this run
// does not write (a trace of a mode not run now) are removed.
ProcessTiming WriteRunOutputs(const ScenarioFile& sc, const RunOutcome& r, io::OutputSet* out,
                              std::chrono::steady_clock::time_point launch, bool timings);

nlohmann::ordered_json VisionJson(const VisionSection& v, const std::string& gl_renderer);

}  // namespace pulsevs::sim
