#pragma once
// The study of a sweep (`pulsevs sweep`, studies/sweep.h): its file and its grid.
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
// Grid points are enumerated cases × the numeric axes of kGridAxes in order × seeds (seeds
// innermost); the point's index is its run id. A point's result depends on the point only
// (its seed is explicit), never on --jobs, sharding or the order of execution.
#include <array>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <optional>
#include <string>
#include <utility>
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

// A numeric axis of the grid: a list of values of one scenario setting, each checked by that
// setting's definition (core/settings.h) and set through it (ScenarioFor). `key` is the
// study's key under grid: and the results.csv column.
struct GridAxis {
  const char* key;
  const char* scenario_key;
  bool needs_vision;  // the base scenario must have a vision section
};
inline constexpr GridAxis kGridAxes[] = {
    {"noise_sigma", "vision.noise_sigma", true},
    {"blur_sigma_px", "vision.blur_sigma_px", true},
    {"latency_frames", "control.latency_frames", false},
    {"drop_probability", "vision.drop_probability", true},
};
inline constexpr std::size_t kNumGridAxes = std::size(kGridAxes);

struct Study {
  std::string path;       // the study file
  std::string base_path;  // the base scenario, resolved
  sim::ScenarioFile base;
  std::vector<control::PaperCase> cases;  // empty: the base's initial pose
  std::vector<control::Modulation> modes;
  std::array<std::vector<double>, kNumGridAxes> axes;  // the values of each kGridAxes entry
  std::vector<std::uint64_t> seeds;
  std::optional<double> max_time_s;
  // Dotted keys set over the study file's own (LoadStudy's overrides), in order.
  std::vector<std::pair<std::string, std::string>> overrides;
  // Every file the study reads, hashed (the fingerprint covers their contents).
  std::vector<StudyInput> inputs;
  // Identifies the study and every file it reads (contents) for --resume.
  std::string fingerprint;
};

struct GridPoint {
  int index = 0;
  std::optional<control::PaperCase> paper_case;
  std::array<double, kNumGridAxes> values{};  // one value of each kGridAxes entry
  std::uint64_t seed = 1;
};

// Throws InputError (file, key, value) on any problem; creates nothing. Everything a run
// would refuse is refused here: each grid point's options and vision settings, the target
// (its mesh, and its texture decoded once), the camera (no lens distortion: the renderer
// draws undistorted cameras only), an occluded feature that the target lacks, a grid of
// more than kMaxGridPoints runs. `overrides`: dotted keys of the study set over the file's
// (io::YamlMap::LoadFile: {"grid.noise_sigma", "[0, 8]"}), validated as the file is; the
// fingerprint covers them (a sweep resumes only with the same ones).
Study LoadStudy(const std::string& path,
                const std::vector<std::pair<std::string, std::string>>& overrides = {});
// The number of grid points, from the axes' sizes without building the grid (overflow
// safe: saturates at kMaxGridPoints + 1).
std::size_t GridSize(const Study& s);
// Throws InputError if the grid holds more than kMaxGridPoints runs.
std::vector<GridPoint> EnumerateGrid(const Study& s);
// The scenario of one grid point (no image dumps).
sim::ScenarioFile ScenarioFor(const Study& s, const GridPoint& p);
// "000042": fixed width so that the text order is the numeric order.
std::string RunId(int index);

}  // namespace pulsevs::studies
