#pragma once
// Sweeps (`pulsevs sweep`): a grid of runs of one base scenario, in parallel, resumable,
// shardable, with one CSV row per run and mode. In three parts: the study file and its grid
// (studies/sweep_study.h), the workers (studies/worker_pool.h, behind RunSweep) and the
// output folder (studies/sweep_output.h, and RunSweep's steps).
#include <string>

#include "studies/sweep_output.h"
#include "studies/sweep_study.h"

namespace pulsevs::studies {

struct SweepOptions {
  std::string out_dir;           // a directory we create, or one of ours (see RunSweep)
  int jobs = 1;                  // workers: this process if 1, else that many forked processes
  int shard_k = 1, shard_n = 1;  // 1-based K of N
  bool resume = false;
  bool progress = false;         // a progress line on stderr
  std::string Validate() const;  // "" or what is wrong with --jobs or --shard
};

struct SweepReport {
  int grid_points = 0, shard_points = 0, skipped = 0, ran = 0;
  int rows = 0;
  double wall_s = 0.0;
  double cpu_s = 0.0;          // CPU time of this process and its workers, user + system
  double cpu_s_per_run = 0.0;  // cpu_s / ran
  double runs_per_minute = 0.0;
  long peak_rss_kib = 0;    // of the largest worker (or of this process, if larger)
  int workers = 0;          // processes that ran (1: this process)
  std::string results_csv;  // DIR/results.csv's text (header and rows)
};

// Runs the study into options.out_dir: DIR/sweep.json (what was swept, with the hash of
// every input file), DIR/parts/<id>.csv (one per finished run, written atomically) with
// DIR/parts/<id>.fnv1a (the FNV-1a hash of the part's bytes, written after it),
// DIR/results.csv (header + the shard's rows sorted by run id), DIR/timing.csv (per run
// made now: cpu and wall seconds). Nothing is written outside DIR.
// Throws InputError, creating nothing, on bad options, an empty DIR name, a DIR that exists
// but is not a directory of this user's (or whose parts/ is not a directory), or a
// non-empty DIR without --resume. With --resume, DIR must hold the same study (the same
// contents of every input file; the message names a changed file), and each part is
// verified (its hash, one row per mode, the grid point's columns, well-formed finite
// numbers): a bad one (truncated, empty, garbage, nan) is run again, never copied.
SweepReport RunSweep(const Study& s, const SweepOptions& o);

}  // namespace pulsevs::studies
