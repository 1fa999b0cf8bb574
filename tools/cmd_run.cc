// pulsevs run: one case of a scenario in every requested mode, with the ideal pose or
// through rendered images (the scenario's `vision` section); traces, frames, summary.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "core/error.h"
#include "io/file.h"
#include "io/text.h"
#include "io/yaml_util.h"
#include "sim/run_output.h"
#include "sim/run_scenario.h"
#include "sim/scenario.h"
#include "tools/commands.h"

namespace pulsevs::tools {
namespace {

struct RunArgs {
  std::string scenario_pos, scenario_opt;
  std::string case_text;
  std::string modes;
  std::string refresh;
  std::string out_dir;
  int dump_images = -1;
  bool no_timing = false;
};

// Whole-process timing, from the launcher's main() to the outputs written.
struct ProcessTiming {
  double process_s = 0.0;               // launch -> every output on disk
  std::optional<double> first_frame_s;  // launch -> first rendered frame (vision runs)
  double real_time_factor = 0.0;
};

void PrintSummary(const sim::RunOutcome& r, const ProcessTiming& pt, const std::string& out_dir) {
  const bool vis = r.experiment.has_estimates;
  std::printf("\n%-6s %5s %5s  %-23s %-23s %9s %9s %8s  %s\n", "mode", "d_v", "d_w",
              vis ? "eps_table true/est" : "eps_table",
              vis ? "delta_table true/est" : "delta_table", "|t| end", "|θu| end", "t_conv",
              "status");
  for (const control::ModeRun& m : r.experiment.runs) {
    char eps[64], del[64], tconv[32];
    if (vis) {
      std::snprintf(eps, sizeof eps, "%.3g / %.3g", m.ripple_table.epsilon,
                    m.ripple_table_estimated.epsilon);
      std::snprintf(del, sizeof del, "%.3g / %.3g", m.ripple_table.delta,
                    m.ripple_table_estimated.delta);
    } else {
      std::snprintf(eps, sizeof eps, "%.4g", m.ripple_table.epsilon);
      std::snprintf(del, sizeof del, "%.4g", m.ripple_table.delta);
    }
    if (m.result.convergence_time_s >= 0) {
      std::snprintf(tconv, sizeof tconv, "%.3f s", m.result.convergence_time_s);
    } else {
      std::snprintf(tconv, sizeof tconv, "never");
    }
    const control::ErrorNorms e = control::ErrorNormsOf(m.result.X_CsC_final);
    std::printf("%-6s %5.2f %5.2f  %-23s %-23s %7.3g m %5.3g rad %8s  %s", NameOf(m.mode), m.duty_v,
                m.duty_w, eps, del, e.translation_m, e.rotation_rad, tconv,
                NameOf(m.result.status));
    if (vis) std::printf(" (%d/%d frames invalid)", m.result.frames_invalid, m.result.frames);
    std::printf("\n");
  }
  if (vis) {
    std::printf("ripple against the ideal noise-free gain run (eps_table): ");
    for (const control::ModeRun& m : r.experiment.runs) {
      std::printf("%s %.3g  ", NameOf(m.mode), m.ripple_table_vs_ideal.epsilon);
    }
    std::printf("\n");
  }
  std::printf(
      "real-time factor %.1f for the whole process (%.2f s simulated in %.2f s from "
      "launch to outputs written",
      pt.real_time_factor, r.simulated_s, pt.process_s);
  if (pt.first_frame_s) std::printf("; first frame at %.3f s", *pt.first_frame_s);
  std::printf("), %.1f for the loop alone (%.2f s)\n", r.real_time_factor, r.wall_s);
  std::printf("outputs: %s/summary.json, trace_<mode>.csv%s\n", out_dir.c_str(),
              vis ? ", frames_<mode>.csv, images/ (if dumped)" : "");
}

// The scenario of the command line (positional or --scenario, not both; default: the paper
// scenario).
sim::ScenarioFile LoadRunScenario(const RunArgs& a) {
  if (!a.scenario_pos.empty() && !a.scenario_opt.empty()) {
    throw InputError("run: give the scenario once (positional or --scenario), not both");
  }
  const std::string scenario_path = a.scenario_pos.empty() ? a.scenario_opt : a.scenario_pos;
  return scenario_path.empty() ? sim::PaperScenario() : sim::LoadScenario(scenario_path);
}

void ApplyCase(const std::string& case_text, sim::ScenarioFile* sc) {
  if (case_text.empty()) return;
  const std::vector<double> v = sim::ParseNumberList(case_text, 3, "--case PHI_XF,PHI_YF,PHI_Z");
  sc->paper_case = control::PaperCase{v[0], v[1], v[2]};
  if (const std::string p = control::PaperCaseProblem(*sc->paper_case); !p.empty()) {
    throw InputError("--case: " + p);
  }
  sc->initial_pose.reset();
}

void ApplyModes(const std::string& modes, control::ExperimentOptions* o) {
  if (modes.empty()) return;
  const std::string problem = control::ParseModes(io::SplitList(modes), &o->modes);
  if (!problem.empty()) throw InputError("--modes: " + problem + " (in '" + modes + "')");
}

void ApplyRefresh(const std::string& refresh, control::ExperimentOptions* o) {
  if (refresh.empty()) return;
  const std::optional<control::PoseRefresh> r = ParseEnum<control::PoseRefresh>(refresh);
  if (!r) {
    throw InputError("--pose-refresh: expected " + EnumChoices<control::PoseRefresh>() + ", got '" +
                     refresh + "'");
  }
  o->refresh = *r;
}

void ApplyDumpImages(int dump_images, sim::ScenarioFile* sc) {
  if (dump_images < 0) return;
  if (!sc->vision) throw InputError("--dump-images needs a scenario with a vision section");
  sc->vision->loop.dump_images_every = dump_images;
}

// summary.json without the timings.
nlohmann::ordered_json SummaryJson(const sim::ScenarioFile& sc, const sim::RunOutcome& r) {
  nlohmann::ordered_json j = sim::SummaryInputs(sc, r.X0);
  if (sc.vision) j["inputs"]["vision"] = sim::VisionJson(*sc.vision, r.gl_renderer);
  j["tuning"] = sim::TuningJson(r.experiment.tuning);
  j["modes"] = nlohmann::ordered_json::object();
  for (const control::ModeRun& m : r.experiment.runs) {
    j["modes"][NameOf(m.mode)] = sim::ModeJson(m, r.experiment.has_estimates);
  }
  if (r.field_of_view_note.size()) j["field_of_view"] = r.field_of_view_note;
  return j;
}

// Measured now: launch -> every output on disk.
ProcessTiming MeasureProcessTiming(const sim::RunOutcome& r) {
  const auto since_launch = [](std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(t - LaunchTime()).count();
  };
  ProcessTiming pt;
  pt.process_s = since_launch(std::chrono::steady_clock::now());
  if (r.first_frame) pt.first_frame_s = since_launch(*r.first_frame);
  pt.real_time_factor = pt.process_s > 0 ? r.simulated_s / pt.process_s : 0.0;
  return pt;
}

void AddTimings(const sim::RunOutcome& r, const ProcessTiming& pt, nlohmann::ordered_json* j) {
  (*j)["wall_time_s"] = r.wall_s;
  (*j)["real_time_factor"] = r.real_time_factor;
  (*j)["process_time_s"] = pt.process_s;
  (*j)["process_real_time_factor"] = pt.real_time_factor;
  if (pt.first_frame_s) (*j)["first_frame_after_launch_s"] = *pt.first_frame_s;
}

void RunRun(const RunArgs& a) {
  sim::ScenarioFile sc = LoadRunScenario(a);
  ApplyCase(a.case_text, &sc);
  ApplyModes(a.modes, &sc.options);
  ApplyRefresh(a.refresh, &sc.options);
  ApplyDumpImages(a.dump_images, &sc);
  sim::RunRequest req;
  req.scenario = sc;
  req.out_dir = a.out_dir;
  req.progress = ::isatty(2);
  const sim::RunOutcome r = sim::RunScenario(req);  // validates everything before writing

  nlohmann::ordered_json j = SummaryJson(sc, r);
  std::filesystem::create_directories(a.out_dir);
  r.WriteFiles(a.out_dir);
  const ProcessTiming pt = MeasureProcessTiming(r);
  if (!a.no_timing) AddTimings(r, pt, &j);
  io::WriteFileAtomic(a.out_dir + "/summary.json", j.dump(2) + "\n");
  PrintSummary(r, pt, a.out_dir);
}

}  // namespace

void RegisterRunCommand(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = Subcommand(app, "run");
  cmd->add_option("scenario", args->scenario_pos, "Scenario YAML (default: the paper scenario)");
  cmd->add_option("--scenario", args->scenario_opt, "Scenario YAML (same as the positional)");
  cmd->add_option("--case", args->case_text,
                  "Paper initial pose PHI_XF,PHI_YF,PHI_Z in degrees (overrides the scenario)");
  cmd->add_option("--modes", args->modes, "Comma-separated modes: gain,pwm,pfm,pfm-grid");
  cmd->add_option("--pose-refresh", args->refresh,
                  "hold (paper), every-tick, predict, poly1 or poly2 (dual-rate polynomial holds)");
  cmd->add_option("--dump-images", args->dump_images,
                  "Write every EVERY-th frame as an annotated PNG under OUT/images (vision)");
  cmd->add_option("--out", args->out_dir, "Output directory")->required();
  cmd->add_flag("--no-timing", args->no_timing,
                "Omit the timings (wall_time_s, real_time_factor, process_*, "
                "first_frame_after_launch_s) so that summary.json is reproducible");
  cmd->callback([args] { RunRun(*args); });
}

}  // namespace pulsevs::tools
