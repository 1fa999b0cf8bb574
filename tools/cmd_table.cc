// pulsevs table: the paper's Tables 1–2 (9 cases × {PWM, PFM}, with (60,10) and (10,60)
// both printed), computed with the ideal pose in the paper scenario, or with --vision
// through rendered images (studies/table_vision.h): the cases that stay in view, or, with a
// control.visibility strategy in the scenario, every case that starts in view.
#include <cstdio>
#include <memory>
#include <string>

#include "io/file.h"
#include "io/output_set.h"
#include "sim/scenario.h"
#include "studies/table.h"
#include "studies/table_vision.h"
#include "tools/commands.h"

namespace pulsevs::tools {
namespace {

struct TableArgs {
  std::string format = "markdown";
  std::string index = "table";
  std::string out_dir;
  std::string scenario;
  bool vision = false;
  int seeds = 3;
  int jobs = 1;
};

void RunTableVision(const TableArgs& a) {
  studies::VisionTableOptions o;
  o.scenario = a.scenario;
  o.seeds = a.seeds;
  o.jobs = a.jobs;
  o.out_dir = a.out_dir;
  const studies::VisionTable t = studies::RunVisionTable(o);  // commits table.csv, table.md
  const std::string& text = a.format == "csv" ? t.csv : t.markdown;
  std::fwrite(text.data(), 1, text.size(), stdout);
}

void RunTable(const TableArgs& a) {
  if (a.vision) return RunTableVision(a);
  const sim::ScenarioFile sc =
      a.scenario.empty() ? sim::PaperScenario() : sim::LoadScenario(a.scenario);
  const studies::PaperTable t = studies::MakePaperTable(sc, a.index == "literal");
  if (!a.out_dir.empty()) {  // table.csv and table.md as one set
    io::CheckOutputDir("table", a.out_dir);
    io::OutputSet out("table", a.out_dir);
    io::WriteFileAtomic(out.Path("table.csv"), t.csv);
    io::WriteFileAtomic(out.Path("table.md"), t.markdown);
    out.Commit();
  }
  const std::string& text = a.format == "csv" ? t.csv : t.markdown;
  std::fwrite(text.data(), 1, text.size(), stdout);
}

}  // namespace

void RegisterTableCommand(CLI::App& app) {
  auto args = std::make_shared<TableArgs>();
  CLI::App* cmd = Subcommand(app, "table");
  cmd->add_option("--format", args->format, "Output format")
      ->check(CLI::IsMember({"markdown", "csv"}))
      ->capture_default_str();
  cmd->add_option("--index", args->index,
                  "Ripple index convention: table (reproduces the published numbers) or "
                  "literal (eq. 20-21 as written)")
      ->check(CLI::IsMember({"table", "literal"}))
      ->capture_default_str();
  cmd->add_option("--out", args->out_dir, "Also write DIR/table.csv and DIR/table.md");
  cmd->add_option("--scenario", args->scenario,
                  "Scenario YAML overriding the paper scenario's parameters (with --vision: "
                  "a scenario with a vision section; default assets/scenarios/paper-vision.yaml, "
                  "the 90 deg camera; assets/scenarios/paper-vision-default.yaml: the default "
                  "camera with a visibility strategy)");
  cmd->add_flag("--vision", args->vision,
                "Through rendered images: every observable case as a sweep in DIR/runs (needs "
                "--out), mean and range over the seeds beside the ideal values; with a "
                "control.visibility strategy, every case that starts in view, the strategy named");
  cmd->add_option("--seeds", args->seeds, "With --vision: seeds 1..N")->capture_default_str();
  cmd->add_option("--jobs", args->jobs, "With --vision: worker processes")->capture_default_str();
  cmd->callback([args] { RunTable(*args); });
}

}  // namespace pulsevs::tools
