#pragma once
// Internal to studies/: what the parts of a sweep share. The grid point's text and the hash
// (sweep_study.cc, used by sweep_output.cc too), and the steps of RunSweep (sweep.cc) in the
// output folder (sweep_output.cc).
#include <filesystem>
#include <string>
#include <vector>

#include "sim/run_scenario.h"
#include "studies/sweep.h"
#include "studies/worker_pool.h"

namespace pulsevs::studies::internal {

// FNV-1a, 64 bits, as 16 hex digits.
std::string Fnv1a(const std::string& s);

// The grid point's fields: the case (3 fields, empty for an explicit pose) and the rest.
std::string CaseFields(const GridPoint& p);
std::string ImageFields(const GridPoint& p);
// One line per grid point: what the run depends on (besides the base scenario).
std::string GridLine(const GridPoint& p);

// Steps of RunSweep, in the output folder.

// DIR new or empty (sweep.json is written) or a sweep to resume; DIR/parts without the
// leftovers of runs killed while writing.
void PrepareOutDir(const Study& s, const SweepOptions& o, const std::vector<GridPoint>& grid);

// What this process's workers run: the shard's grid points without a part on disk.
struct Runs {
  const Study* study = nullptr;
  std::filesystem::path parts;
  std::vector<const GridPoint*> mine, todo;  // the shard's points; those still to run
  int skipped = 0;                           // finished before
};

// The shard's grid points; with --resume, a part on disk that fails verification is
// removed (said on stderr) and run again.
Runs SelectRuns(const Study& s, const std::vector<GridPoint>& grid, const SweepOptions& o);

// Writes the part of grid point p, the CSV rows of its finished run r (one per mode, in the
// study's mode order), and then its hash.
void WritePart(const std::filesystem::path& parts, const GridPoint& p, const sim::RunOutcome& r);

// DIR/results.csv: the shard's rows in run id order, from the parts on disk. Returns its text.
std::string CollectParts(const Runs& runs, const std::filesystem::path& dir);

// DIR/timing.csv: wall and CPU seconds of each run made now (timings[i]: runs.todo[i]), in
// run id order.
void WriteTiming(const Runs& runs, const std::vector<JobTiming>& timings,
                 const std::filesystem::path& dir);

}  // namespace pulsevs::studies::internal
