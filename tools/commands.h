#pragma once
// The pulsevs commands. The top-level list (name and one-line description) lives in
// kCommands so that the launcher (main.cc) can print `pulsevs --help` without loading the
// engine; each Register* fills in its subcommand's options and callback (callbacks throw
// InputError on bad input: exit 2).
#include <CLI/CLI.hpp>
#include <chrono>
#include <string>

namespace pulsevs::tools {

struct CommandInfo {
  const char* name;
  const char* description;
};

inline constexpr CommandInfo kCommands[] = {
    {"table", "Reproduce the paper's Tables 1-2 (ripple of PWM and PFM) with the ideal pose"},
    {"run",
     "Run one case in every requested mode (ideal pose, or through rendered images when the "
     "scenario has a vision section); write traces and a summary"},
    {"render", "Render a target at a pose (X_CT) or a paper case to a PNG (headless EGL)"},
    {"bench", "Speed measurements; each prints one JSON object on stdout"},
    {"pose-study",
     "Monte Carlo of pose estimators vs the Cramér–Rao bound (synthetic or rendered)"},
    {"sweep",
     "Run a study: a grid of cases x modes x image noise x blur x latency x drops x seeds "
     "through the vision loop; one CSV row per run and mode"},
    {"vary",
     "Run a scenario over variants: any of its keys (robot drives, friction, pose refresh, "
     "...) each over a list of values; one CSV row per variant and mode"},
    {"visibility",
     "Benchmark keeping the target in view: paper cases and seeded random initial poses x "
     "visibility strategies x modes; success, border distance, convergence against the ideal"},
    {"keys",
     "List every scenario and study key: type, default, range, unit and description "
     "(docs/scenario-keys.md)"},
    {"merge",
     "Join sweep results.csv files (shards) into one sorted by run id; refuses duplicate run "
     "ids and different headers"},
};

// The top-level app: its flags and one empty subcommand per kCommands entry. The launcher
// and the engine both build it here, so `pulsevs --help` reads the same from either.
inline void AddTopLevel(CLI::App& app) {
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "Print help for every command");
  for (const CommandInfo& c : kCommands) app.add_subcommand(c.name, c.description);
}
inline constexpr const char* kAppDescription =
    "pulsevs: pulse-modulated (PWM/PFM) visual servoing laboratory";

// The subcommand `name` of kCommands (created by AddTopLevel).
inline CLI::App* Subcommand(CLI::App& app, const char* name) { return app.get_subcommand(name); }

// The engine's entry point: parses argv with every command registered and runs it.
// Exit status: 0 success, 1 runtime failure, 2 usage or input error.
int RunCommandLine(int argc, char** argv);
// When the process started: the launcher's main() (main.cc hands it to the engine), else
// when the engine was loaded. For the whole-process timings of `run`.
std::chrono::steady_clock::time_point LaunchTime();

void RegisterTableCommand(CLI::App& app);
void RegisterRunCommand(CLI::App& app);
void RegisterRenderCommand(CLI::App& app);
// `bench`: its subcommands (`bench render`, `bench vision`, `bench loop`) are added through
// BenchCommand().
CLI::App* BenchCommand(CLI::App& app);
void RegisterBenchRenderCommand(CLI::App& app);
void RegisterPoseStudyCommand(CLI::App& app);
void RegisterBenchVisionCommand(CLI::App& app);  // `bench vision`
void RegisterBenchLoopCommand(CLI::App& app);    // `bench loop`
void RegisterSweepCommand(CLI::App& app);        // `sweep` and `merge`
void RegisterVaryCommand(CLI::App& app);
void RegisterKeysCommand(CLI::App& app);
void RegisterVisibilityCommand(CLI::App& app);

// tools/<script_name> DIR with /usr/bin/python3, without a shell (io::RunProgram); its
// failure is the command's (std::runtime_error: exit 1, one line).
void RunPlotScript(const char* command, const char* script_name, const std::string& dir);

}  // namespace pulsevs::tools
