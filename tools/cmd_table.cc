// pulsevs table: the paper's Tables 1–2 (9 cases × {PWM, PFM}, with (60,10) and (10,60)
// both printed), computed with the ideal pose in the paper scenario.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>

#include "control/experiment.h"
#include "core/error.h"
#include "io/file.h"
#include "io/text.h"
#include "io/yaml_util.h"
#include "sim/scenario.h"
#include "tools/commands.h"

namespace pulsevs::tools {
namespace {

// Published values (paper units: PWM ×1e-3, PFM ×1e-5, table convention), as restated in
// the method spec §7. Only the (10,10) rows are restated there.
struct Published {
  double phi_xf, phi_yf, phi_z, ratio, eps_pwm, del_pwm, eps_pfm, del_pfm;
};
constexpr Published kPublished[] = {
    {10, 10, 30, 0.75, 4.1, 1.8, 5.9, 1.03},
    {10, 10, 100, 0.65, 7.3, 2.2, 23.3, 5.20},
    {10, 10, 180, 0.60, 12.9, 4.3, 45.4, 11.33},
};

const Published* FindPublished(const control::PaperCase& c) {
  for (const Published& p : kPublished) {
    if (p.phi_xf == c.phi_xf_deg && p.phi_yf == c.phi_yf_deg && p.phi_z == c.phi_z_deg) {
      return &p;
    }
  }
  return nullptr;
}

struct TableArgs {
  std::string format = "markdown";
  std::string index = "table";
  std::string out_dir;
  std::string scenario;
};

std::string Fixed(double v, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

void RunTable(const TableArgs& a) {
  const sim::ScenarioFile sc =
      a.scenario.empty() ? sim::PaperScenario() : sim::LoadScenario(a.scenario);
  control::ExperimentOptions o = sc.options;
  o.modes = {control::Modulation::kPwm, control::Modulation::kPfm};
  const bool literal = a.index == "literal";
  std::string csv = "phi_xf_deg,phi_yf_deg,phi_z_deg,ratio,mode,epsilon,delta,n_ticks\n";
  std::string md;
  md += std::string("Ripple indices, ") + (literal ? "literal eq. 20-21" : "table convention") +
        " (PWM x1e-3, PFM x1e-5); published values from the paper in parentheses where the "
        "method spec restates them.\n\n";
  md += "| phi_XF | phi_YF | phi_Z | ratio | eps PWM | Delta PWM | eps PFM | Delta PFM | N |\n";
  md += "|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const control::PaperCase& c : control::PaperTableCases()) {
    const control::ExperimentResult r =
        control::RunExperiment(o, control::PaperInitialPose(c, o.depth_m));
    const control::ModeRun* pwm = r.Find(control::Modulation::kPwm);
    const control::ModeRun* pfm = r.Find(control::Modulation::kPfm);
    const control::RippleIndices& ipwm = literal ? pwm->ripple_literal : pwm->ripple_table;
    const control::RippleIndices& ipfm = literal ? pfm->ripple_literal : pfm->ripple_table;
    const std::string angles = io::Num(c.phi_xf_deg) + "," + io::Num(c.phi_yf_deg) + "," +
                               io::Num(c.phi_z_deg) + "," + io::Num(r.tuning.ratio());
    csv += angles + ",pwm," + io::Num(ipwm.epsilon) + "," + io::Num(ipwm.delta) + "," +
           std::to_string(r.run_ticks) + "\n";
    csv += angles + ",pfm," + io::Num(ipfm.epsilon) + "," + io::Num(ipfm.delta) + "," +
           std::to_string(r.run_ticks) + "\n";
    const Published* p = literal ? nullptr : FindPublished(c);
    auto cell = [&](double ours, double scale, int digits, double published) {
      std::string s = Fixed(ours / scale, digits);
      if (p) s += " (" + Fixed(published, digits) + ")";
      return s;
    };
    md += "| " + io::Num(c.phi_xf_deg) + " | " + io::Num(c.phi_yf_deg) + " | " +
          io::Num(c.phi_z_deg) + " | " + Fixed(r.tuning.ratio(), 2) +
          (p ? " (" + Fixed(p->ratio, 2) + ")" : "") + " | " +
          cell(ipwm.epsilon, 1e-3, 2, p ? p->eps_pwm : 0) + " | " +
          cell(ipwm.delta, 1e-3, 2, p ? p->del_pwm : 0) + " | " +
          cell(ipfm.epsilon, 1e-5, 2, p ? p->eps_pfm : 0) + " | " +
          cell(ipfm.delta, 1e-5, 2, p ? p->del_pfm : 0) + " | " + std::to_string(r.run_ticks) +
          " |\n";
  }
  const std::string& text = a.format == "csv" ? csv : md;
  if (!a.out_dir.empty()) {
    std::filesystem::create_directories(a.out_dir);
    io::WriteFileAtomic(a.out_dir + "/table.csv", csv);
    io::WriteFileAtomic(a.out_dir + "/table.md", md);
  }
  std::fwrite(text.data(), 1, text.size(), stdout);
}

}  // namespace

void RegisterTableCommand(CLI::App& app) {
  auto args = std::make_shared<TableArgs>();
  CLI::App* cmd = app.add_subcommand(
      "table", "Reproduce the paper's Tables 1-2 (ripple of PWM and PFM) with the ideal pose");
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
