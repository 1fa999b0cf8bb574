// pulsevs visibility: the benchmark of issue 23 (3), keeping the target in view: paper cases
// and seeded random initial poses × visibility strategies × modes (studies/visibility_study.h).
#include <unistd.h>

#include <cstdio>
#include <memory>
#include <string>

#include "core/error.h"
#include "studies/visibility_study.h"
#include "tools/commands.h"

namespace pulsevs::tools {
namespace {

struct VisibilityArgs {
  std::string study;
  std::string out_dir;
  int jobs = 1;
};

void RunVisibilityCommand(const VisibilityArgs& a) {
  studies::VisibilityRunOptions o;
  o.out_dir = a.out_dir;
  o.jobs = a.jobs;
  o.progress = ::isatty(2);
  if (const std::string p = o.Validate(); !p.empty()) throw InputError(p);
  // Everything validated (and the random poses drawn) before anything is created.
  const studies::VisibilityStudy s = studies::LoadVisibilityStudy(a.study);
  const studies::VisibilityReport r = studies::RunVisibilityStudy(s, o);
  std::printf(
      "%s\noutputs: %s/runs.csv, visibility.csv, visibility.md (%d poses, %d runs, %d rows; "
      "%d workers, %.1f s wall, %.1f s CPU)\n",
      r.table_md.c_str(), a.out_dir.c_str(), r.poses, r.jobs, r.rows, r.workers, r.wall_s, r.cpu_s);
}

}  // namespace

void RegisterVisibilityCommand(CLI::App& app) {
  CLI::App* c = Subcommand(app, "visibility");
  auto args = std::make_shared<VisibilityArgs>();
  c->add_option("study", args->study,
                "Study YAML (base, strategies, modes, paper_cases, random, max_time_s; see "
                "assets/studies/visibility.yaml)")
      ->required();
  c->add_option("--out", args->out_dir,
                "Output directory (runs.csv, visibility.csv, visibility.md)")
      ->required();
  c->add_option("--jobs", args->jobs,
                "Workers: processes of one core and one EGL context each (default 1)");
  c->callback([args] { RunVisibilityCommand(*args); });
}

}  // namespace pulsevs::tools
