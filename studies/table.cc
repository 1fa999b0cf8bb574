#include "studies/table.h"

#include <cstdio>

#include "control/experiment.h"
#include "io/text.h"

namespace pulsevs::studies {

using sim::InitialPose;
using sim::ScenarioFile;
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

std::string Fixed(double v, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

// One case's ripple indices of PWM and PFM.
struct CaseRow {
  control::PaperCase c;
  double ratio = 0.0;
  control::RippleIndices pwm, pfm;
  int ticks = 0;
};

CaseRow RunCase(const control::ExperimentOptions& o, const control::PaperCase& c, bool literal) {
  const control::ExperimentResult r =
      control::RunExperiment(o, control::PaperInitialPose(c, o.depth_m));
  const control::ModeRun* pwm = r.Find(control::Modulation::kPwm);
  const control::ModeRun* pfm = r.Find(control::Modulation::kPfm);
  return CaseRow{c, r.tuning.ratio(), literal ? pwm->ripple_literal : pwm->ripple_table,
                 literal ? pfm->ripple_literal : pfm->ripple_table, r.run_ticks};
}

std::string CsvLines(const CaseRow& row) {
  const control::PaperCase& c = row.c;
  const std::string angles = io::Num(c.phi_xf_deg) + "," + io::Num(c.phi_yf_deg) + "," +
                             io::Num(c.phi_z_deg) + "," + io::Num(row.ratio);
  return angles + ",pwm," + io::Num(row.pwm.epsilon) + "," + io::Num(row.pwm.delta) + "," +
         std::to_string(row.ticks) + "\n" + angles + ",pfm," + io::Num(row.pfm.epsilon) + "," +
         io::Num(row.pfm.delta) + "," + std::to_string(row.ticks) + "\n";
}

// `p`: the published values to print beside ours, if any.
std::string MarkdownLine(const CaseRow& row, const Published* p) {
  const control::PaperCase& c = row.c;
  auto cell = [&](double ours, double scale, int digits, double published) {
    std::string s = Fixed(ours / scale, digits);
    if (p) s += " (" + Fixed(published, digits) + ")";
    return s;
  };
  return "| " + io::Num(c.phi_xf_deg) + " | " + io::Num(c.phi_yf_deg) + " | " +
         io::Num(c.phi_z_deg) + " | " + Fixed(row.ratio, 2) +
         (p ? " (" + Fixed(p->ratio, 2) + ")" : "") + " | " +
         cell(row.pwm.epsilon, 1e-3, 2, p ? p->eps_pwm : 0) + " | " +
         cell(row.pwm.delta, 1e-3, 2, p ? p->del_pwm : 0) + " | " +
         cell(row.pfm.epsilon, 1e-5, 2, p ? p->eps_pfm : 0) + " | " +
         cell(row.pfm.delta, 1e-5, 2, p ? p->del_pfm : 0) + " | " + std::to_string(row.ticks) +
         " |\n";
}

}  // namespace

PaperTable MakePaperTable(const ScenarioFile& scenario, bool literal) {
  control::ExperimentOptions o = scenario.options;
  o.modes = {control::Modulation::kPwm, control::Modulation::kPfm};
  PaperTable t;
  t.csv = "phi_xf_deg,phi_yf_deg,phi_z_deg,ratio,mode,epsilon,delta,n_ticks\n";
  t.markdown += std::string("Ripple indices, ") +
                (literal ? "literal eq. 20-21" : "table convention") +
                " (PWM x1e-3, PFM x1e-5); published values from the paper in parentheses where "
                "the method spec restates them.\n\n";
  t.markdown +=
      "| phi_XF | phi_YF | phi_Z | ratio | eps PWM | Delta PWM | eps PFM | Delta PFM | N |\n";
  t.markdown += "|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const control::PaperCase& c : control::PaperTableCases()) {
    const CaseRow row = RunCase(o, c, literal);
    t.csv += CsvLines(row);
    t.markdown += MarkdownLine(row, literal ? nullptr : FindPublished(c));
  }
  return t;
}

}  // namespace pulsevs::studies
