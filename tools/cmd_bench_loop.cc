// pulsevs bench loop: the whole loop per vision frame (render + detect + pose + the 20
// control ticks of one period), on one worker.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <memory>
#include <nlohmann/json.hpp>
#include <vector>

#include "control/experiment.h"
#include "control/pbvs.h"
#include "core/error.h"
#include "io/target_io.h"
#include "sim/robot_settings.h"
#include "sim/run_scenario.h"
#include "sim/scenario.h"
#include "sim/stats.h"
#include "tools/commands.h"

namespace pulsevs::tools {
namespace {

// Times the interval between successive captures: one frame of the loop.
class TimedSource final : public control::PoseSource {
 public:
  explicit TimedSource(sim::VisionLoop* loop) : loop_(loop) {}
  control::Measurement Measure(double t, const Pose& X) override {
    const auto now = std::chrono::steady_clock::now();
    if (started_)
      intervals_ms.push_back(std::chrono::duration<double, std::milli>(now - last_).count());
    started_ = true;
    control::Measurement m = loop_->Measure(t, X);
    last_ = now;
    return m;
  }
  std::vector<double> intervals_ms;

 private:
  sim::VisionLoop* loop_;
  bool started_ = false;
  std::chrono::steady_clock::time_point last_;
};

struct Args {
  std::string scenario;
  std::string mode = "pfm";
};

void Run(const Args& a) {
  sim::ScenarioFile sc = sim::LoadScenario(
      a.scenario.empty() ? io::AssetsRoot() + "/scenarios/default.yaml" : a.scenario);
  if (!sc.vision) throw InputError(sc.path + ": vision: bench loop needs a vision section");
  sc.vision->dump_images_every = 0;
  std::vector<control::Modulation> modes;
  const std::string problem = control::ParseModes({a.mode}, &modes);
  if (!problem.empty()) throw InputError("--mode: " + problem);
  const control::Modulation mode = modes.front();
  control::ExperimentOptions o = sc.options;
  std::unique_ptr<sim::VisionLoop> owned;
  sim::VisionLoop* loop = sim::MakeVisionLoop(sc, "", &o, nullptr, &owned);
  const Pose X0 = sim::InitialPose(sc);
  o.modes = {mode};
  TimedSource timed(loop);
  // Runs through the loop: the timed mode and, unless it is gain, the gain-tuning
  // reference with the same noise (the ideal gain run does not render).
  int loop_runs = 0;
  std::size_t loop_frames = 0;
  control::ExperimentHooks hooks;
  hooks.source = [&](control::Modulation m) -> control::PoseSource* {
    loop_frames += loop->frames().size();
    ++loop_runs;
    loop->Reset(sc.vision->seed, control::ToString(m));
    return m == mode ? static_cast<control::PoseSource*>(&timed) : loop;
  };
  // With a robot section the arm carries the camera, as in `pulsevs run`.
  if (sc.robot) hooks.plant = sim::RobotPlantHook(*sc.robot, o.time.ts);
  const double render0 = loop->render_seconds(), vision0 = loop->vision_seconds();
  const std::clock_t cpu0 = std::clock();
  control::RunExperiment(o, X0, hooks);
  const double cpu = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
  loop_frames += loop->frames().size();
  const double per_frame = 1e3 / static_cast<double>(std::max<std::size_t>(1, loop_frames));
  const double median = sim::Percentile(timed.intervals_ms, 0.5);
  nlohmann::ordered_json j;
  j["scenario"] = sc.path;
  j["mode"] = a.mode;
  j["plant"] = sc.robot ? "robot " + sc.robot->model : std::string("free-flying");
  j["frames"] = static_cast<int>(timed.intervals_ms.size());
  j["median_ms_per_frame"] = median;
  j["p90_ms_per_frame"] = sim::Percentile(timed.intervals_ms, 0.9);
  j["real_time_factor"] = median > 0 ? o.time.tbar * 1e3 / median : 0.0;
  // Means over every frame of the runs through the loop (the median above is per frame of
  // the timed mode).
  j["render_ms_per_frame_mean"] = (loop->render_seconds() - render0) * per_frame;
  j["vision_ms_per_frame_mean"] = (loop->vision_seconds() - vision0) * per_frame;
  j["cpu_s_per_run"] = cpu / std::max(1, loop_runs);  // process CPU time per loop run
  j["gl_renderer"] = loop->gl_info().gl_renderer;
  std::printf("%s\n", j.dump(2).c_str());
}

}  // namespace

void RegisterBenchLoopCommand(CLI::App& app) {
  auto args = std::make_shared<Args>();
  CLI::App* cmd = BenchCommand(app)->add_subcommand(
      "loop", "Time the closed loop per vision frame (render + detect + pose + 20 ticks); JSON");
  cmd->add_option("scenario", args->scenario,
                  "Scenario YAML with a vision section (default assets/scenarios/default.yaml)");
  cmd->add_option("--mode", args->mode, "Mode to time (gain, pwm, pfm, pfm-grid)")
      ->capture_default_str();
  cmd->callback([args] { Run(*args); });
}

}  // namespace pulsevs::tools
