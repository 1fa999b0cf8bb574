#pragma once
// `pulsevs visibility`: the benchmark of issue 23 (3), keeping the target in view. Every
// initial pose of a set (paper cases, then seeded random poses) is run with every
// visibility strategy (control/visibility.h) in every mode, through the base scenario
// (through images when it has a vision section), beside one unconstrained ideal run per
// pose that gives each mode's ideal convergence time.
//
// Study files (YAML):
//
//   base: ../scenarios/default.yaml     # the scenario, relative to the study file
//   strategies: [none, switched, hybrid, barrier]   # control.visibility, each once
//   modes: [gain, pwm, pfm]             # optional, else the base's
//   paper_cases: in-view                # optional (default in-view), or none, or a list
//                                       # [[10, 10, 180], ...] of (phi_xf, phi_yf, phi_z) deg
//   random: {count: 200, seed: 1, max_rotation_z_deg: 180, max_tilt_deg: 60,
//            max_translation_m: 0.2, max_depth_m: 0.25, in_view_px: 20}
//                                       # optional (absent: no random poses); every key of
//                                       # it optional, the defaults shown
//   max_time_s: 20                      # optional (default 20): each run's length, in
//                                       # (0, 1e5] s; every run stops once converged
//
// The camera is the one the runs bound their features with (sim::RunScenario):
// control.visibility_camera, else the vision section's camera, else default-640x480; a base
// with neither a vision section nor control.visibility_camera has its strategy runs given
// the default camera too, so that every run measures min_border_px.
//
// In view at t = 0 (StartView): from X_C*C0, every feature point of the target (the vision
// section's target's, else the base's square) is in front of the camera (z > 0), the outline
// of its ideal pinhole image (K (x/z, y/z), no lens distortion, with the disc's image radius
// r f/z) is inside the image (FeatureBorderDistancePx > 0, as the runs' min_border_px; at
// least in_view_px for the random poses), and the plate faces the camera within
// kMaxObservableTiltDeg (table --vision's rule: the (60, 60, ·) paper cases start 85° off
// the optical axis and are left out). `in-view` keeps the paper cases of
// control::PaperTableCases() that are in view, in table order (a listed case is kept as
// given, in view or not).
//
// Random initial poses X_C*C0 (frames as core/pose.h; R_C*C0 the camera's orientation in
// C*, p_C*oC0o its optical centre in C*). With e = std::mt19937_64(seed) and
// u = (e() >> 11) · 2⁻⁵³ ∈ [0, 1) (53-bit doubles drawn from the engine's output, the same
// with every standard library), each draw takes six u in this order:
//     φ_z = (2u₁ − 1) max_rotation_z         about the optical axis,
//     α   = 2π u₂                            the tilt axis's direction in the image plane,
//     τ   = u₃ max_tilt                      the tilt angle,
//     δ   = ((2u₄ − 1) max_translation, (2u₅ − 1) max_translation, (2u₆ − 1) max_depth),
// and gives
//     R_C*C0 = Exp(τ (cos α, sin α, 0)) · Exp((0, 0, φ_z))   (Exp: the rotation of θu),
//     p_C*oC0o = c − R_C*C0 c + δ,   c = (0, 0, D), D = desired_depth_m,
// the paper's construction (control::PaperInitialPose: the camera turned about the target
// centre) moved by δ. A draw is kept when the target is in view from it with in_view_px;
// draws go on until `count` are kept. More than kMaxDrawsPerPose · count draws is an
// InputError (the ranges leave the target out of view too often).
//
// Jobs (studies/worker_pool.h, --jobs workers): one per pose and run kind, the pose's ideal
// run first and then its strategies in the study's order (job = pose · (1 + S) + k). Each
// writes its rows to a part file in the output set's staging folder; the parts are joined in
// job order, so the outputs are byte-identical for any --jobs.
//
// Outputs (one io::OutputSet in DIR):
//  - runs.csv: one row per pose × strategy × mode (kRunColumns), in job then mode order;
//  - visibility.csv and visibility.md: per source (paper, random) × strategy × mode, the
//    runs, successes, border distances, active fraction, convergence ratio, path ratio,
//    rotation excursion and ripple (kTableColumns; the strategy none rows are the baseline).
// A success is a run that converged (status converged) with no invalid frame and every
// feature's true image inside the image all along (min_border_px > 0).
#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "control/experiment.h"
#include "control/visibility.h"
#include "core/camera.h"
#include "core/pose.h"
#include "sim/scenario.h"

namespace pulsevs::studies {

inline constexpr int kMaxRandomPoses = 10000;
inline constexpr long kMaxDrawsPerPose = 1000;

struct RandomPoseOptions {
  int count = 200;
  std::uint64_t seed = 1;
  double max_rotation_z_deg = 180.0;  // [0, 180]
  double max_tilt_deg = 60.0;         // [0, kMaxObservableTiltDeg]
  double max_translation_m = 0.2;     // [0, 10]
  double max_depth_m = 0.25;          // [0, 10]
  double in_view_px = 20.0;           // [0, 1000]
};

// What "in view at t = 0" is judged by.
struct StartView {
  PinholeCamera camera;
  std::vector<Eigen::Vector3d> points_Cs;  // the target's feature points in C*
  std::vector<double> radii_m;             // their radii (discs; 0 for points and corners)
  // The least distance (px) of any feature's outline in its ideal image to the image border
  // from X_C*C0 (control::FeatureBorderDistancePx, as the runs' min_border_px); −∞ when one is
  // not in front of the camera.
  double BorderPx(const Pose& X_CsC0) const;
  // The angle (deg) between the plate's normal (the z axis of T, which X_C*T does not turn)
  // and the optical axis of C0.
  static double TiltDeg(const Pose& X_CsC0);
  // In view with at least `margin_px` (> 0 when margin_px is 0) and a plate tilted at most
  // kMaxObservableTiltDeg.
  bool InView(const Pose& X_CsC0, double margin_px) const;
};

// The camera of a scenario's runs, as a name or path (as the header says).
std::string StudyCamera(const sim::ScenarioFile& base);
// The study's start view for a scenario: that camera and its target's points at X_C*T.
// Throws InputError naming `where` and the camera or target.
StartView StartViewFor(const sim::ScenarioFile& base, const std::string& where);

// The random pose set (the header's draw). Throws InputError "<where>: random: ..." when
// the draws run out.
std::vector<Pose> DrawRandomPoses(const RandomPoseOptions& o, const StartView& view, double depth_m,
                                  const std::string& where = "random");
// The paper cases of control::PaperTableCases() in view (margin 0), in table order.
std::vector<control::PaperCase> InViewPaperCases(const StartView& view, double depth_m);

struct StudyPose {
  int id = 0;
  std::optional<control::PaperCase> paper_case;  // nullopt: a random pose
  Pose X_CsC0;
};

struct VisibilityStudy {
  std::string path, base_path;
  sim::ScenarioFile base;
  std::vector<control::Visibility> strategies;
  std::vector<control::Modulation> modes;
  std::optional<RandomPoseOptions> random;
  double max_time_s = 20.0;
  StartView view;
  std::string camera;            // the camera's name or path (as the header says)
  std::vector<StudyPose> poses;  // the paper cases, then the random poses
};

// Throws InputError (file, key, value) on any problem; creates nothing. Every job's
// scenario is checked as a run checks it.
VisibilityStudy LoadVisibilityStudy(const std::string& path);

// The scenario of a pose's strategy run, and of its ideal run (the base without its vision
// section, strategy none, no camera bound).
sim::ScenarioFile StrategyScenario(const VisibilityStudy& s, const StudyPose& p,
                                   control::Visibility strategy);
sim::ScenarioFile IdealScenario(const VisibilityStudy& s, const StudyPose& p);

// runs.csv's columns, and those of visibility.csv.
extern const std::vector<std::string> kRunColumns;
extern const std::vector<std::string> kTableColumns;

struct VisibilityRunOptions {
  std::string out_dir;
  int jobs = 1;           // 1 to 256
  bool progress = false;  // a progress line on stderr
  std::string Validate() const;
};

struct VisibilityReport {
  int poses = 0, jobs = 0, rows = 0, workers = 0;
  double wall_s = 0.0, cpu_s = 0.0;
  std::string table_md;  // visibility.md
};

// Runs the study into options.out_dir (runs.csv, visibility.csv, visibility.md as one set).
// Throws InputError, writing nothing, on bad options or an --out that cannot hold outputs.
VisibilityReport RunVisibilityStudy(const VisibilityStudy& s, const VisibilityRunOptions& o);

}  // namespace pulsevs::studies
