// pulsevs sweep: a grid of runs of one scenario (cases × modes × noise × blur × latency ×
// drop rate × seeds), in parallel, resumable and shardable; pulsevs merge joins shards.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/error.h"
#include "io/process.h"
#include "io/target_io.h"
#include "studies/sweep.h"
#include "tools/commands.h"

namespace pulsevs::tools {

void RunPlotScript(const char* command, const char* script_name, const std::string& dir) {
  const std::string script = io::AssetsRoot() + "/../tools/" + script_name;
  io::ProgramResult r;
  try {
    r = io::RunProgram({"/usr/bin/python3", script, dir});
  } catch (const InputError& e) {
    throw std::runtime_error(std::string(command) + ": plotting failed: " + e.what());
  }
  if (r.exit_status != 0) {
    throw std::runtime_error(std::string(command) + ": plotting failed: " + script + ": " +
                             r.Describe());
  }
}

namespace {

struct SweepArgs {
  std::string study;
  std::string out_dir;
  int jobs = 1;
  std::string shard;
  bool resume = false;
  bool plot = false;
};

void ParseShard(const std::string& text, int* k, int* n) {
  const std::size_t slash = text.find('/');
  bool ok = slash != std::string::npos && slash > 0 && slash + 1 < text.size();
  if (ok) {
    const std::string a = text.substr(0, slash), b = text.substr(slash + 1);
    ok = a.find_first_not_of("0123456789") == std::string::npos &&
         b.find_first_not_of("0123456789") == std::string::npos && a.size() < 9 && b.size() < 9;
    if (ok) {
      *k = std::atoi(a.c_str());
      *n = std::atoi(b.c_str());
      ok = *n >= 1 && *k >= 1 && *k <= *n;
    }
  }
  if (!ok) {
    throw InputError("sweep: --shard: expected K/N with 1 <= K <= N (e.g. 2/3), got '" + text +
                     "'");
  }
}

void RunSweepCommand(const SweepArgs& a) {
  studies::SweepOptions o;
  o.out_dir = a.out_dir;
  o.jobs = a.jobs;
  o.resume = a.resume;
  o.progress = ::isatty(2);
  if (!a.shard.empty()) ParseShard(a.shard, &o.shard_k, &o.shard_n);
  const std::string problem = o.Validate();
  if (!problem.empty()) throw InputError(problem);
  const studies::Study s =
      studies::LoadStudy(a.study);  // validates everything before anything is created
  // The plots are drawn in the output set's staging folder: they appear with results.csv.
  const studies::SweepReport r = studies::RunSweepThen(s, o, [&a](const std::string& staging) {
    if (a.plot) RunPlotScript("sweep", "plot_sweep.py", staging);
  });
  std::printf("%s\n", studies::SweepReportJson(a.study, o, r).c_str());
}

struct MergeArgs {
  std::vector<std::string> inputs;
  std::string out;
};

}  // namespace

void RegisterSweepCommand(CLI::App& app) {
  auto args = std::make_shared<SweepArgs>();
  CLI::App* cmd = Subcommand(app, "sweep");
  cmd->add_option("study", args->study, "Study YAML (see assets/studies/noise.yaml)")->required();
  cmd->add_option("--out", args->out_dir, "Output directory (new or empty, or --resume)")
      ->required();
  cmd->add_option("--jobs", args->jobs,
                  "Workers: processes of one core and one EGL context each (default 1)");
  cmd->add_option("--shard", args->shard,
                  "Run only grid points with index % N == K-1 (K/N, 1-based); join the "
                  "shards' results.csv with `pulsevs merge`");
  cmd->add_flag("--resume", args->resume,
                "Continue the sweep in --out: skip finished runs (a sweep with the same study)");
  cmd->add_flag("--plot", args->plot, "Plot ripple against noise (tools/plot_sweep.py) at the end");
  cmd->callback([args] { RunSweepCommand(*args); });

  auto margs = std::make_shared<MergeArgs>();
  CLI::App* merge = Subcommand(app, "merge");
  merge->add_option("parts", margs->inputs, "results.csv files of the shards")->required();
  merge->add_option("--out", margs->out, "Merged CSV file")->required();
  merge->callback([margs] {
    const int rows = studies::MergeSweepCsv(margs->inputs, margs->out);
    std::printf("%s: %d rows from %zu files\n", margs->out.c_str(), rows, margs->inputs.size());
  });
}

}  // namespace pulsevs::tools
