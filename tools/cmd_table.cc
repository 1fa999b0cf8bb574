// pulsevs table: the paper's Tables 1–2 (9 cases × {PWM, PFM}, with (60,10) and (10,60)
// both printed), computed with the ideal pose in the paper scenario.
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "io/file.h"
#include "sim/scenario.h"
#include "sim/table.h"
#include "tools/commands.h"

namespace pulsevs::tools {
namespace {

struct TableArgs {
  std::string format = "markdown";
  std::string index = "table";
  std::string out_dir;
  std::string scenario;
};

void RunTable(const TableArgs& a) {
  const sim::ScenarioFile sc =
      a.scenario.empty() ? sim::PaperScenario() : sim::LoadScenario(a.scenario);
  const sim::PaperTable t = sim::MakePaperTable(sc, a.index == "literal");
  if (!a.out_dir.empty()) {
    std::filesystem::create_directories(a.out_dir);
    io::WriteFileAtomic(a.out_dir + "/table.csv", t.csv);
    io::WriteFileAtomic(a.out_dir + "/table.md", t.markdown);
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
                  "Scenario YAML overriding the paper scenario's parameters");
  cmd->callback([args] { RunTable(*args); });
}

}  // namespace pulsevs::tools
