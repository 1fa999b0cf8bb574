#pragma once
// The paper's Tables 1–2 (`pulsevs table`): the ripple of PWM and PFM in the 9 cases of
// control::PaperTableCases() ((60, 10) and (10, 60) both), computed with the ideal pose in
// a scenario, with the published values where the method spec restates them.
#include <string>

#include "sim/scenario.h"

namespace pulsevs::studies {

struct PaperTable {
  std::string csv;       // phi_xf_deg,phi_yf_deg,phi_z_deg,ratio,mode,epsilon,delta,n_ticks
  std::string markdown;  // paper units (PWM x1e-3, PFM x1e-5), published values in parentheses
};

// Runs the scenario's experiment (its modes replaced by PWM and PFM) for every paper case.
// `literal`: the ripple indices of eq. 20-21 as written instead of the table convention
// (which reproduces the published numbers; only it is compared with them).
PaperTable MakePaperTable(const sim::ScenarioFile& scenario, bool literal);

}  // namespace pulsevs::studies
