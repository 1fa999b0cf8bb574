#pragma once
// Sweeps (`pulsevs sweep`): a grid of runs of one base scenario, in parallel, resumable,
// shardable, with one CSV row per run and mode.
//
// Study files (YAML):
//
//   base: ../scenarios/default.yaml   # scenario, relative to the study file
//   grid:                             # every key optional; absent: the base's value
//     cases: [[10, 10, 180], [10, 10, 30]]   # paper cases (phi_xf, phi_yf, phi_z) in deg
//     modes: [gain, pwm, pfm]          # run together in one experiment per grid point
//     noise_sigma: [0, 1, 2, 4]        # gray levels
//     blur_sigma_px: [0.5]
//     latency_frames: [0]
//     drop_probability: [0]
//     seeds: [1, 2, 3]                 # or {first: 1, count: 3}
//   max_time_s: 8                      # optional: overrides the base's run.max_time_s
//
// Grid points are enumerated cases × noise × blur × latency × drop × seeds (seeds
// innermost); the point's index is its run id. A point's result depends on the point only
// (its seed is explicit), never on --jobs, sharding or the order of execution.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "control/experiment.h"
#include "control/schedule.h"
#include "sim/scenario.h"

namespace pulsevs::studies {

// The most runs a study may hold (run ids have 6 digits). The grid's size is computed from
// its axes before the grid is built, so a larger study is refused without allocating it.
inline constexpr std::size_t kMaxGridPoints = 999999;

// A file a study reads, and the FNV-1a hash of its bytes when the study was loaded.
struct StudyInput {
  std::string role;  // "study", "base", "target", "mesh", "texture", "camera", "robot"
  std::string path;
  std::string fnv1a;  // 16 hex digits
};

struct Study {
  std::string path;       // the study file
  std::string base_path;  // the base scenario, resolved
  sim::ScenarioFile base;
  std::vector<control::PaperCase> cases;  // empty: the base's initial pose
  std::vector<control::Modulation> modes;
  std::vector<double> noise_sigma, blur_sigma_px, drop_probability;
  std::vector<int> latency_frames;
  std::vector<std::uint64_t> seeds;
  std::optional<double> max_time_s;
  // Every file the study reads, hashed (the fingerprint covers their contents).
  std::vector<StudyInput> inputs;
  // Identifies the study and every file it reads (contents) for --resume.
  std::string fingerprint;
};

struct GridPoint {
  int index = 0;
  std::optional<control::PaperCase> paper_case;
  double noise_sigma = 0.0, blur_sigma_px = 0.0, drop_probability = 0.0;
  int latency_frames = 0;
  std::uint64_t seed = 1;
};

// Throws InputError (file, key, value) on any problem; creates nothing. Everything a run
// would refuse is refused here: each grid point's options and vision settings, the target
// (its mesh, and its texture decoded once), the camera (no lens distortion: the renderer
// draws undistorted cameras only), an occluded feature that the target lacks, a grid of
// more than kMaxGridPoints runs.
Study LoadStudy(const std::string& path);
// The number of grid points, from the axes' sizes without building the grid (overflow
// safe: saturates at kMaxGridPoints + 1).
std::size_t GridSize(const Study& s);
// Throws InputError if the grid holds more than kMaxGridPoints runs.
std::vector<GridPoint> EnumerateGrid(const Study& s);
// The scenario of one grid point (no image dumps).
sim::ScenarioFile ScenarioFor(const Study& s, const GridPoint& p);
// "000042": fixed width so that the text order is the numeric order.
std::string RunId(int index);

// The results.csv header line (with its newline).
std::string SweepCsvHeader();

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
  long peak_rss_kib = 0;  // of the largest worker (or of this process, if larger)
  int workers = 0;        // processes that ran (1: this process)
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

// Joins results CSVs (same header) into one sorted by run id; a run id in two inputs is
// an InputError. Returns the number of rows.
int MergeSweepCsv(const std::vector<std::string>& inputs, const std::string& out);

}  // namespace pulsevs::studies
