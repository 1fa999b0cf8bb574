// One paper case run from a program of one's own, against the installed libraries: the
// installed assets (a scenario, the paper-dots target by name), the ideal pose, PWM and PFM.
// Prints the assets folder and the ripple; exit status 0 when the run converged.
#include <cstdio>

#include "io/target_io.h"
#include "sim/run_scenario.h"
#include "sim/scenario.h"

int main() {
  using namespace pulsevs;
  const std::string assets = io::AssetsRoot();
  std::printf("assets: %s\n", assets.c_str());
  const io::TargetAsset target = io::LoadTarget("paper-dots");
  std::printf("target: %s, %zu features\n", target.target.name.c_str(),
              target.target.features.size());
  sim::RunRequest req;
  req.scenario = sim::LoadScenario(assets + "/scenarios/paper.yaml",
                                   {{"initial", "{paper_case: [10, 10, 30]}"}});
  req.traces = false;
  const sim::RunOutcome out = sim::RunScenario(req);
  bool converged = true;
  for (const control::ModeRun& m : out.experiment.runs) {
    std::printf("%s: %s, epsilon_table %.6g, delta_table %.6g\n", NameOf(m.mode),
                NameOf(m.result.status), m.ripple_table.epsilon, m.ripple_table.delta);
    converged = converged && m.result.status == control::RunStatus::kConverged;
  }
  return converged ? 0 : 1;
}
