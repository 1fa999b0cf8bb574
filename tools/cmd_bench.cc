// `pulsevs bench`: the parent of the speed measurements (`bench render`, and the
// subcommands other modules add through BenchCommand()).
#include "tools/commands.h"

namespace pulsevs::tools {

CLI::App* BenchCommand(CLI::App& app) {
  CLI::App* bench = Subcommand(app, "bench");
  bench->require_subcommand(1);
  return bench;
}

}  // namespace pulsevs::tools
