// pulsevs bench loop: the whole loop per vision frame (studies::BenchLoop).
#include <cstdio>
#include <memory>

#include "studies/bench.h"
#include "tools/commands.h"

namespace pulsevs::tools {

void RegisterBenchLoopCommand(CLI::App& app) {
  auto args = std::make_shared<studies::BenchLoopOptions>();
  CLI::App* cmd = BenchCommand(app)->add_subcommand(
      "loop", "Time the closed loop per vision frame (render + detect + pose + 20 ticks); JSON");
  cmd->add_option("scenario", args->scenario,
                  "Scenario YAML with a vision section (default assets/scenarios/default.yaml)");
  cmd->add_option("--mode", args->mode, "Mode to time (gain, pwm, pfm, pfm-grid)")
      ->capture_default_str();
  cmd->callback([args] { std::printf("%s\n", studies::BenchLoop(*args).c_str()); });
}

}  // namespace pulsevs::tools
