#pragma once
// `pulsevs table --vision`: the paper's Tables 1–2 through rendered images. Every case of
// control::PaperTableCases() that can be observed runs through the vision loop as a sweep
// (studies/sweep.h: seeds 1..N, gain, PWM and PFM per experiment, out_dir/runs, --jobs,
// resumable); per case and modulated mode the table gives ε and Δ (table convention) of the
// true centre, of the estimated one, and of the true centre against the ideal noise-free
// gain run, as mean, min and max over the seeds, beside the ideal-pose values. A case that
// cannot be observed is listed with its reason, never dropped: its plate starts tilted more
// than kMaxObservableTiltDeg from the optical axis, or its features leave the camera's image
// on the ideal (ideal-pose, gain-tuned) trajectory.
//
// With a visibility strategy (control.visibility other than none, control/visibility.h) the
// constraint is what keeps the features in the image, so every case whose features all
// start inside it, and whose plate starts within kMaxObservableTiltDeg of the optical axis,
// is run; a case that starts out of view is listed with how many features are out, the one
// farthest out and by how many pixels. (The paper's initial poses turn the camera about the
// target's centre, which starts on the optical axis: on the default 640x480 camera every
// case starts in view, at least 130 px inside, and the (60, 60, ·) cases, 85° off the axis,
// are the 3 of 12 not run.) The table then names the strategy (a line above the markdown
// table, a `visibility` column in the CSV) and adds per row how many runs converged and
// their mean convergence time; ε ideal and Δ ideal stay the unconstrained ideal-pose values.
// With none, the cases, the runs and both files are as they always were.
#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

#include "control/experiment.h"
#include "core/camera.h"
#include "sim/scenario.h"

namespace pulsevs::studies {

inline constexpr double kMaxObservableTiltDeg = 80.0;

// The cases table --vision runs, in table order and each once, and why the others are not
// run, by case key "φ_XF,φ_YF,φ_Z" (io::Num of each angle). `camera` is the one that renders
// (the vision section's), `points_T` the target's feature points. With control.visibility
// none this runs each case's ideal gain trajectory (LeavesViewAt); with a strategy it looks
// at the start only (no run, no rendering).
struct VisionCaseSelection {
  std::vector<control::PaperCase> run;
  std::map<std::string, std::string> note;
};
VisionCaseSelection SelectVisionCases(const sim::ScenarioFile& sc, const PinholeCamera& camera,
                                      const std::vector<Eigen::Vector3d>& points_T);

struct VisionTableOptions {
  std::string scenario;  // with a vision section; "" = assets/scenarios/paper-vision.yaml
  int seeds = 3;
  int jobs = 1;
  std::string out_dir;  // required: study.yaml, runs/ (the sweep), table.csv, table.md
  std::string Validate() const;
};

struct VisionTable {
  std::string csv;       // one row per case and mode (pwm, pfm); stable columns
  std::string markdown;  // the same, compact
};

// Runs the table into options.out_dir and commits DIR/table.csv and DIR/table.md there as one
// output set (io/output_set.h). Throws InputError, writing nothing, for bad options, a
// scenario without a vision section, a symbolic link among DIR's entries, or a DIR/runs
// that does not belong to this very study (DIR/study.yaml must hold its bytes; the sweep
// then checks the rest).
VisionTable RunVisionTable(const VisionTableOptions& options);

}  // namespace pulsevs::studies
