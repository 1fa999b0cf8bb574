#include "studies/sweep.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "core/error.h"
#include "io/output_set.h"
#include "sim/run_scenario.h"
#include "studies/sweep_internal.h"
#include "studies/worker_pool.h"

namespace pulsevs::studies {

using internal::Runs;
using sim::RunRequest;
using sim::RunScenario;
using sim::VisionLoopCache;

namespace {

// One worker's job function: runs runs.todo[i] and writes its part. Its vision loop (the
// worker's EGL context and texture) is reused between the worker's runs.
JobFunction SweepWorker(const Runs& runs) {
  auto loops = std::make_shared<VisionLoopCache>();
  return [&runs, loops](std::size_t i) {
    const GridPoint& p = *runs.todo[i];
    RunRequest req;
    req.scenario = ScenarioFor(*runs.study, p);
    req.traces = false;
    req.loops = loops.get();
    internal::WritePart(runs.parts, p, RunScenario(req));
  };
}

// The progress line after each run: one write(2) each, so that lines of different workers
// do not mix.
std::function<void(int)> ProgressLine(const Runs& runs) {
  const int total = static_cast<int>(runs.todo.size());
  const int skipped = runs.skipped;
  return [total, skipped](int n) {
    char line[96];
    std::snprintf(line, sizeof line, "\rsweep: %d/%d runs (%d done before)%s", n, total, skipped,
                  n == total ? "\n" : "");
    std::fputs(line, stderr);
  };
}

}  // namespace

std::string SweepOptions::Validate() const {
  if (out_dir.empty()) return "sweep: --out: expected a directory name, got ''";
  if (jobs < 1 || jobs > 256) {
    return "sweep: --jobs: expected 1 to 256 workers, got " + std::to_string(jobs);
  }
  if (shard_n < 1 || shard_k < 1 || shard_k > shard_n) {
    return "sweep: --shard: expected K/N with 1 <= K <= N, got " + std::to_string(shard_k) + "/" +
           std::to_string(shard_n);
  }
  return "";
}

SweepReport RunSweep(const Study& s, const SweepOptions& o) { return RunSweepThen(s, o, {}); }

SweepReport RunSweepThen(const Study& s, const SweepOptions& o,
                         const std::function<void(const std::string& staging)>& finish) {
  const std::string problem = o.Validate();
  if (!problem.empty()) throw InputError(problem);
  const std::vector<GridPoint> grid = EnumerateGrid(s);
  internal::PrepareOutDir(s, o, grid);
  const Runs runs = internal::SelectRuns(s, grid, o);
  SweepReport rep;
  rep.grid_points = static_cast<int>(grid.size());
  rep.shard_points = static_cast<int>(runs.mine.size());
  rep.skipped = runs.skipped;
  WorkerPoolOptions pool;
  pool.workers = std::min<int>(o.jobs, std::max<int>(1, runs.todo.size()));
  pool.name = "sweep";
  pool.killed_note =
      "the finished runs are kept in " + runs.parts.string() + ", --resume continues";
  if (o.progress) pool.on_done = ProgressLine(runs);
  pool.one_core_per_worker = true;
  const WorkerPoolReport done = RunWorkerPool(
      runs.todo.size(), [&runs] { return SweepWorker(runs); }, pool);
  rep.wall_s = done.wall_s;
  rep.cpu_s = done.cpu_s;
  rep.ran = done.done;
  io::OutputSet out("sweep", o.out_dir);  // results.csv, timing.csv (and `finish`'s) as one set
  rep.results_csv = internal::CollectParts(runs, out.staging());
  rep.rows = static_cast<int>(std::count(rep.results_csv.begin(), rep.results_csv.end(), '\n')) - 1;
  internal::WriteTiming(runs, done.timings, out.staging());
  if (finish) finish(out.staging());
  out.Commit();
  rep.cpu_s_per_run = rep.ran > 0 ? rep.cpu_s / rep.ran : 0.0;
  rep.runs_per_minute = rep.wall_s > 0 ? 60.0 * rep.ran / rep.wall_s : 0.0;
  rep.peak_rss_kib = std::max(done.worker_peak_rss_kib, PeakRssKib());
  rep.workers = pool.workers;
  return rep;
}

}  // namespace pulsevs::studies
