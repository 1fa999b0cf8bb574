// The engine of the `pulsevs` command line (libpulsevs_cli.so, loaded by main.cc): every
// command registered, argv parsed, the command run.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <exception>

#include "core/error.h"
#include "io/text.h"
#include "studies/bench.h"
#include "tools/commands.h"

namespace pulsevs::tools {
namespace {

// steady_clock nanoseconds at the launcher's main(); 0 until it says (or if it never does).
std::int64_t g_launch_ns = 0;
const std::chrono::steady_clock::time_point g_engine_loaded = std::chrono::steady_clock::now();

}  // namespace

std::chrono::steady_clock::time_point LaunchTime() {
  if (g_launch_ns == 0) return g_engine_loaded;
  return std::chrono::steady_clock::time_point(std::chrono::nanoseconds(g_launch_ns));
}

int RunCommandLine(int argc, char** argv) {
  CLI::App app{kAppDescription};
  AddTopLevel(app);
  RegisterTableCommand(app);
  RegisterRunCommand(app);
  RegisterRenderCommand(app);
  RegisterBenchRenderCommand(app);
  RegisterPoseStudyCommand(app);
  RegisterBenchVisionCommand(app);
  RegisterBenchLoopCommand(app);
  RegisterSweepCommand(app);
  RegisterVaryCommand(app);
  RegisterKeysCommand(app);
  RegisterVisibilityCommand(app);
  // Arguments reach the outputs (paths and names in summary.json): refuse what JSON cannot
  // hold before anything runs.
  for (int i = 1; i < argc; ++i) {
    if (const std::string p = io::Utf8Problem(argv[i]); !p.empty()) {
      std::fprintf(stderr, "pulsevs: error: argument %d '%s': %s\n", i,
                   io::EscapeInvalidUtf8(argv[i]).c_str(), p.c_str());
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One line, like every other error (CLI11's own report is two).
    std::fprintf(stderr, "pulsevs: error: %s (see --help)\n", e.what());
    return 2;
  } catch (const pulsevs::InputError& e) {
    std::fprintf(stderr, "pulsevs: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "pulsevs: failure: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace pulsevs::tools

// The launcher's start, which main.cc hands over (if it has this symbol) before the command.
extern "C" __attribute__((visibility("default"))) void pulsevs_cli_set_launch_ns(
    std::int64_t steady_ns) {
  pulsevs::tools::g_launch_ns = steady_ns;
}

// The symbol main.cc looks up with dlsym.
extern "C" __attribute__((visibility("default"))) int pulsevs_cli_main(int argc, char** argv) {
  return pulsevs::tools::RunCommandLine(argc, argv);
}
