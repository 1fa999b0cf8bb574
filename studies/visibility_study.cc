#include "studies/visibility_study.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <utility>

#include "core/error.h"
#include "io/camera_io.h"
#include "io/file.h"
#include "io/output_set.h"
#include "io/target_io.h"
#include "io/text.h"
#include "io/yaml_util.h"
#include "sim/run_scenario.h"
#include "studies/stats.h"
#include "studies/table_vision.h"
#include "studies/worker_pool.h"

namespace pulsevs::studies {

using control::Visibility;
using sim::ScenarioFile;

namespace {

namespace fs = std::filesystem;

constexpr double kDegToRad = M_PI / 180.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A 53-bit double in [0, 1) from the engine's next output (not uniform_real_distribution,
// whose output differs between standard libraries).
double Uniform01(std::mt19937_64* e) { return static_cast<double>((*e)() >> 11) * 0x1.0p-53; }

// One draw of the header's construction: six numbers, in their order.
Pose DrawPose(std::mt19937_64* e, const RandomPoseOptions& o, double depth_m) {
  double u[6];
  for (double& x : u) x = Uniform01(e);
  const double phi_z = (2.0 * u[0] - 1.0) * o.max_rotation_z_deg * kDegToRad;
  const double alpha = 2.0 * M_PI * u[1];
  const double tilt = u[2] * o.max_tilt_deg * kDegToRad;
  const Eigen::Vector3d delta((2.0 * u[3] - 1.0) * o.max_translation_m,
                              (2.0 * u[4] - 1.0) * o.max_translation_m,
                              (2.0 * u[5] - 1.0) * o.max_depth_m);
  const Eigen::Matrix3d R =
      RotationFromThetaU(tilt * Eigen::Vector3d(std::cos(alpha), std::sin(alpha), 0.0)) *
      RotationFromThetaU(Eigen::Vector3d(0.0, 0.0, phi_z));
  const Eigen::Vector3d c(0.0, 0.0, depth_m);
  return Pose(R, c - R * c + delta);
}

}  // namespace

double StartView::BorderPx(const Pose& X_CsC0) const {
  const Pose X_C0Cs = X_CsC0.inverse();
  double least = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < points_Cs.size(); ++j) {
    const Eigen::Vector3d p = X_C0Cs * points_Cs[j];
    if (!(p.z() > 0.0)) return -std::numeric_limits<double>::infinity();
    const double r = radii_m.empty() ? 0.0 : radii_m[j];
    least = std::min(least, control::FeatureBorderDistancePx(camera, p, r));
  }
  return least;
}

double StartView::TiltDeg(const Pose& X_CsC0) {
  // The plate's normal in C0: R_C*C0ᵀ e_z (R_C*T = I); its angle to C0's z axis.
  return std::acos(std::min(1.0, std::abs(X_CsC0.rotation()(2, 2)))) / kDegToRad;
}

bool StartView::InView(const Pose& X_CsC0, double margin_px) const {
  if (!(TiltDeg(X_CsC0) <= kMaxObservableTiltDeg)) return false;
  const double b = BorderPx(X_CsC0);
  return margin_px > 0.0 ? b >= margin_px : b > 0.0;
}

std::string StudyCamera(const ScenarioFile& base) {
  if (!base.options.visibility.camera.empty()) return base.options.visibility.camera;
  return base.vision ? base.vision->camera : "default-640x480";
}

StartView StartViewFor(const ScenarioFile& base, const std::string& where) {
  StartView v;
  const std::string camera = StudyCamera(base);
  try {
    v.camera = io::LoadCamera(sim::ResolveCameraPath(camera));
  } catch (const InputError& e) {
    throw InputError(where + ": the camera '" + camera + "': " + e.what());
  }
  std::vector<Eigen::Vector3d> p_T = base.options.PointsT();
  if (base.vision) {
    try {
      const PlanarTarget target = io::LoadTarget(base.vision->target).target;
      p_T = target.Points();
      for (const TargetFeature& f : target.features) v.radii_m.push_back(f.radius_m);
    } catch (const InputError& e) {
      throw InputError(where + ": the target '" + base.vision->target + "': " + e.what());
    }
  }
  const Pose X_CsT = base.options.X_CsT();
  for (const Eigen::Vector3d& p : p_T) v.points_Cs.push_back(X_CsT * p);
  return v;
}

std::vector<Pose> DrawRandomPoses(const RandomPoseOptions& o, const StartView& view, double depth_m,
                                  const std::string& where) {
  std::mt19937_64 engine(o.seed);
  std::vector<Pose> kept;
  const long cap = kMaxDrawsPerPose * o.count;
  for (long draws = 0; static_cast<int>(kept.size()) < o.count; ++draws) {
    if (draws == cap) {
      throw InputError(where + ": only " + std::to_string(kept.size()) + " of " +
                       std::to_string(o.count) + " poses in view (in_view_px " +
                       io::Num(o.in_view_px) + ") after " + std::to_string(cap) +
                       " draws; narrow the ranges or lower in_view_px");
    }
    const Pose X = DrawPose(&engine, o, depth_m);
    if (view.InView(X, o.in_view_px)) kept.push_back(X);
  }
  return kept;
}

std::vector<control::PaperCase> InViewPaperCases(const StartView& view, double depth_m) {
  std::vector<control::PaperCase> out;
  for (const control::PaperCase& c : control::PaperTableCases()) {
    if (view.InView(control::PaperInitialPose(c, depth_m), 0.0)) out.push_back(c);
  }
  return out;
}

const std::vector<std::string> kRunColumns = {"pose_id",
                                              "source",
                                              "phi_xf_deg",
                                              "phi_yf_deg",
                                              "phi_z_deg",
                                              "tx",
                                              "ty",
                                              "tz",
                                              "rx",
                                              "ry",
                                              "rz",
                                              "strategy",
                                              "mode",
                                              "status",
                                              "frames",
                                              "frames_invalid",
                                              "success",
                                              "min_border_px",
                                              "active_fraction",
                                              "convergence_time_s",
                                              "t_ideal_s",
                                              "convergence_ratio",
                                              "convergence_time_translation_s",
                                              "convergence_time_rotation_s",
                                              "path_length_m",
                                              "path_ratio",
                                              "rotation_path_rad",
                                              "rotation_excursion_rad",
                                              "epsilon_table",
                                              "delta_table"};

const std::vector<std::string> kTableColumns = {"source",
                                                "strategy",
                                                "mode",
                                                "runs",
                                                "success",
                                                "success_pct",
                                                "min_border_px_min",
                                                "min_border_px_median",
                                                "active_fraction_mean",
                                                "convergence_ratio_median",
                                                "convergence_ratio_max",
                                                "within_1_5x_fraction",
                                                "path_ratio_median",
                                                "rotation_excursion_extra_rad_median",
                                                "epsilon_median",
                                                "delta_median"};

namespace {

// The columns of runs.csv that the joining and the table read (kRunColumns' order).
enum Col {
  kPoseId = 0,
  kSource = 1,
  kRx = 8,
  kStrategy = 11,
  kMode = 12,
  kSuccess = 16,
  kMinBorder = 17,
  kActive = 18,
  kConvergence = 19,
  kIdeal = 20,
  kRatio = 21,
  kPathRatio = 25,
  kExcursion = 27,
  kEpsilon = 28,
  kDelta = 29,
};

// Whether Col names the columns of kRunColumns it means (checked before a study runs).
bool ColumnsAgree() {
  const std::pair<Col, const char*> named[] = {{kPoseId, "pose_id"},
                                               {kSource, "source"},
                                               {kRx, "rx"},
                                               {kStrategy, "strategy"},
                                               {kMode, "mode"},
                                               {kSuccess, "success"},
                                               {kMinBorder, "min_border_px"},
                                               {kActive, "active_fraction"},
                                               {kConvergence, "convergence_time_s"},
                                               {kIdeal, "t_ideal_s"},
                                               {kRatio, "convergence_ratio"},
                                               {kPathRatio, "path_ratio"},
                                               {kExcursion, "rotation_excursion_rad"},
                                               {kEpsilon, "epsilon_table"},
                                               {kDelta, "delta_table"}};
  for (const auto& [col, name] : named) {
    if (kRunColumns[col] != name) return false;
  }
  return kRunColumns.size() == kDelta + 1u;
}

// Steps of LoadVisibilityStudy.

// base: the scenario, relative to the study file, loaded (and so checked) now.
void LoadBase(const io::YamlMap& root, VisibilityStudy* s) {
  const std::string rel = root.GetString("base");
  fs::path bp(rel);
  if (bp.is_relative()) bp = fs::path(s->path).parent_path() / bp;
  s->base_path = bp.lexically_normal().string();
  try {
    s->base = sim::LoadScenario(s->base_path);
  } catch (const InputError& e) {
    root.Fail("base", e.what());  // the study, then the base's file, key and value
  }
  s->base.path = s->base_path;
}

// strategies: a non-empty list of distinct strategy names.
std::vector<Visibility> ParseStrategies(const io::YamlMap& root) {
  const std::vector<std::string> names = root.GetStrings("strategies");
  const std::string choices = EnumChoices<Visibility>();
  if (names.empty()) root.Fail("strategies", "expected a non-empty list of " + choices);
  std::vector<Visibility> out;
  for (const std::string& n : names) {
    const std::optional<Visibility> v = ParseEnum<Visibility>(n);
    if (!v) root.Fail("strategies", "expected " + choices + ", got '" + n + "'");
    if (std::find(out.begin(), out.end(), *v) != out.end()) {
      root.Fail("strategies", "duplicate strategy '" + n + "'");
    }
    out.push_back(*v);
  }
  return out;
}

// modes (control::ParseModes); absent: the base's modes.
std::vector<control::Modulation> ParseStudyModes(const io::YamlMap& root, const ScenarioFile& b) {
  if (!root.Has("modes")) return b.options.modes;
  std::vector<control::Modulation> modes;
  const std::string problem = control::ParseModes(root.GetStrings("modes"), &modes);
  if (!problem.empty()) root.Fail("modes", problem);
  return modes;
}

// Element `i` of paper_cases: [phi_xf, phi_yf, phi_z] in degrees.
control::PaperCase ParseCase(const io::YamlMap& root, const YAML::Node& e, std::size_t i) {
  const std::string at = "element " + std::to_string(i) + ": ";
  std::vector<double> a;
  if (e.IsSequence() && e.size() == 3) {
    std::vector<std::string> items;
    for (const YAML::Node& x : e) items.push_back(x.IsScalar() ? x.Scalar() : std::string());
    if (!io::ParseFiniteNumbers(items, &a).empty()) a.clear();
  }
  if (a.size() != 3) {
    YAML::Emitter em;
    em << YAML::Flow << e;
    root.Fail("paper_cases", at + "expected [phi_xf, phi_yf, phi_z] in degrees, got " + em.c_str());
  }
  const control::PaperCase c{a[0], a[1], a[2]};
  if (const std::string p = control::PaperCaseProblem(c); !p.empty()) {
    root.Fail("paper_cases", at + p);
  }
  return c;
}

bool SameCase(const control::PaperCase& a, const control::PaperCase& b) {
  return a.phi_xf_deg == b.phi_xf_deg && a.phi_yf_deg == b.phi_yf_deg && a.phi_z_deg == b.phi_z_deg;
}

// paper_cases: in-view (the default), none, or a list of distinct cases.
std::vector<control::PaperCase> ParsePaperCases(const io::YamlMap& root, const VisibilityStudy& s) {
  const char* key = "paper_cases";
  if (!root.Has(key)) return InViewPaperCases(s.view, s.base.options.depth_m);
  const YAML::Node n = root.GetNode(key);
  if (n.IsScalar() && n.Scalar() == "in-view") {
    return InViewPaperCases(s.view, s.base.options.depth_m);
  }
  if (n.IsScalar() && n.Scalar() == "none") return {};
  if (!n.IsSequence() || n.size() == 0) {
    root.Fail(key, "expected in-view, none or a non-empty list of [phi_xf, phi_yf, phi_z] (deg)");
  }
  std::vector<control::PaperCase> out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const control::PaperCase c = ParseCase(root, n[i], i);
    for (const control::PaperCase& o : out) {
      if (SameCase(o, c)) root.Fail(key, "duplicate case at element " + std::to_string(i));
    }
    out.push_back(c);
  }
  return out;
}

// m.key, a number in [lo, hi] (absent: fallback).
double Bounded(const io::YamlMap& m, const char* key, double fallback, double lo, double hi,
               const std::string& what) {
  const double v = m.GetDouble(key, fallback);
  if (!(v >= lo && v <= hi)) m.Fail(key, io::Expected(what, v));
  return v;
}

// random: every key optional (RandomPoseOptions' defaults).
RandomPoseOptions ParseRandom(const io::YamlMap& root) {
  const io::YamlMap m = root.GetMap("random");
  RandomPoseOptions o;
  o.count = m.GetInt("count", o.count);
  if (o.count < 1 || o.count > kMaxRandomPoses) {
    m.Fail("count", "expected 1 to " + std::to_string(kMaxRandomPoses) + " poses, got " +
                        std::to_string(o.count));
  }
  const double seed = m.GetDouble("seed", 1.0);
  if (!(seed >= 0.0 && seed <= 4294967295.0 && std::floor(seed) == seed)) {
    m.Fail("seed", io::Expected("a whole seed from 0 to 2^32 - 1", seed));
  }
  o.seed = static_cast<std::uint64_t>(seed);
  o.max_rotation_z_deg = Bounded(m, "max_rotation_z_deg", o.max_rotation_z_deg, 0.0, 180.0,
                                 "an angle in [0, 180] deg");
  o.max_tilt_deg = Bounded(m, "max_tilt_deg", o.max_tilt_deg, 0.0, kMaxObservableTiltDeg,
                           "an angle in [0, " + io::Num(kMaxObservableTiltDeg) + "] deg");
  o.max_translation_m =
      Bounded(m, "max_translation_m", o.max_translation_m, 0.0, 10.0, "a distance in [0, 10] m");
  o.max_depth_m = Bounded(m, "max_depth_m", o.max_depth_m, 0.0, 10.0, "a distance in [0, 10] m");
  o.in_view_px = Bounded(m, "in_view_px", o.in_view_px, 0.0, 1000.0, "a margin in [0, 1000] px");
  m.CheckNoUnknownKeys();
  return o;
}

// Every job's scenario, checked as a run checks it (nothing is created on bad input).
void CheckScenarios(const VisibilityStudy& s) {
  auto check = [&s](const ScenarioFile& sc, const std::string& what) {
    std::string problem = sc.options.Validate();
    if (problem.empty() && sc.vision) problem = sim::ValidateVision(*sc.vision);
    if (!problem.empty()) throw InputError(s.path + ": " + what + ": " + problem);
  };
  const StudyPose& p = s.poses.front();
  check(IdealScenario(s, p), "the ideal run");
  for (Visibility v : s.strategies) check(StrategyScenario(s, p, v), NameOf(v));
}

}  // namespace

VisibilityStudy LoadVisibilityStudy(const std::string& path) {
  const io::YamlMap root = io::YamlMap::LoadFile(path);
  VisibilityStudy s;
  s.path = path;
  LoadBase(root, &s);
  s.strategies = ParseStrategies(root);
  s.modes = ParseStudyModes(root, s.base);
  s.max_time_s = Bounded(root, "max_time_s", s.max_time_s, 0.0, 1e5, "a duration in (0, 1e5] s");
  if (s.max_time_s == 0.0) root.Fail("max_time_s", io::Expected("a duration in (0, 1e5] s", 0.0));
  if (root.Has("random")) s.random = ParseRandom(root);
  s.camera = StudyCamera(s.base);
  s.view = StartViewFor(s.base, s.path + ": base " + s.base_path);
  const std::vector<control::PaperCase> cases = ParsePaperCases(root, s);
  root.CheckNoUnknownKeys();
  const double D = s.base.options.depth_m;
  for (const control::PaperCase& c : cases) {
    s.poses.push_back({static_cast<int>(s.poses.size()), c, control::PaperInitialPose(c, D)});
  }
  if (s.random) {
    for (const Pose& X : DrawRandomPoses(*s.random, s.view, D, s.path + ": random")) {
      s.poses.push_back({static_cast<int>(s.poses.size()), std::nullopt, X});
    }
  }
  if (s.poses.empty()) {
    root.Fail("paper_cases", "no initial pose: no paper case is kept and there is no random:");
  }
  CheckScenarios(s);
  return s;
}

ScenarioFile StrategyScenario(const VisibilityStudy& s, const StudyPose& p, Visibility strategy) {
  ScenarioFile sc = s.base;
  sc.paper_case.reset();
  sc.initial_pose = p.X_CsC0;
  sc.options.modes = s.modes;
  sc.options.max_time_s = s.max_time_s;
  sc.options.stop_on_converge = true;
  sc.options.visibility.strategy = strategy;
  // Without a vision section the runs bind the default camera only for a strategy: name it,
  // so that strategy none measures its border distances too.
  if (!sc.vision && sc.options.visibility.camera.empty()) sc.options.visibility.camera = s.camera;
  if (sc.vision) sc.vision->loop.dump_images_every = 0;
  return sc;
}

ScenarioFile IdealScenario(const VisibilityStudy& s, const StudyPose& p) {
  ScenarioFile sc = StrategyScenario(s, p, Visibility::kNone);
  sc.vision.reset();
  sc.options.visibility.camera.clear();
  return sc;
}

std::string VisibilityRunOptions::Validate() const {
  if (out_dir.empty()) return "visibility: --out: expected a directory name, got ''";
  if (jobs < 1 || jobs > 256) {
    return "visibility: --jobs: expected 1 to 256 workers, got " + std::to_string(jobs);
  }
  return "";
}

namespace {

// Steps of RunVisibilityStudy.

// The pose's columns of runs.csv, pose_id to rz. (Built by appending: GCC 12 -O3 warns
// falsely, -Wrestrict, on "literal" + std::string.)
std::string PoseFields(const StudyPose& p) {
  std::string s = std::to_string(p.id);
  s += p.paper_case ? ",paper," : ",random,";
  if (p.paper_case) {
    s.append(io::Num(p.paper_case->phi_xf_deg)).append(",");
    s.append(io::Num(p.paper_case->phi_yf_deg)).append(",");
    s.append(io::Num(p.paper_case->phi_z_deg));
  } else {
    s += ",,";
  }
  const Eigen::Vector3d t = p.X_CsC0.translation(), r = p.X_CsC0.ThetaU();
  for (double x : {t.x(), t.y(), t.z(), r.x(), r.y(), r.z()}) s.append(",").append(io::Num(x));
  return s;
}

// A time of RunResult (< 0: never) as a CSV field.
std::string TimeField(double t) { return io::CsvField(t >= 0.0 ? t : kNaN); }

// One mode's row (t_ideal_s and convergence_ratio empty: JoinParts fills them).
std::string ModeRow(const std::string& pose, const StudyPose& p, Visibility v,
                    const control::ModeRun& m) {
  const control::RunResult& r = m.result;
  const bool success =
      r.status == control::RunStatus::kConverged && r.frames_invalid == 0 && r.min_border_px > 0.0;
  const double t0 = p.X_CsC0.translation().norm();
  std::string row = pose;
  auto add = [&row](const std::string& x) { row.append(",").append(x); };
  add(NameOf(v));
  add(NameOf(m.mode));
  add(NameOf(r.status));
  add(std::to_string(r.frames));
  add(std::to_string(r.frames_invalid));
  add(success ? "1" : "0");
  add(io::CsvField(r.min_border_px));
  add(io::CsvField(r.ticks > 0 ? static_cast<double>(r.visibility_active_ticks) / r.ticks : kNaN));
  add(TimeField(r.convergence_time_s));
  add("");
  add("");
  add(TimeField(r.convergence_time_translation_s));
  add(TimeField(r.convergence_time_rotation_s));
  add(io::CsvField(r.path_length_m));
  add(io::CsvField(t0 > 0.0 ? r.path_length_m / t0 : kNaN));
  add(io::CsvField(r.rotation_path_rad));
  add(io::CsvField(r.rotation_excursion_rad));
  add(io::CsvField(m.ripple_table.epsilon));
  add(io::CsvField(m.ripple_table.delta));
  return row + '\n';
}

std::string PartPath(const fs::path& parts, std::size_t job) {
  char name[32];
  std::snprintf(name, sizeof name, "%06zu.csv", job);
  return (parts / name).string();
}

// One worker's job function: job = pose · (1 + S) + k runs the pose's ideal run (k = 0) or
// strategy k − 1 and writes its part: "mode,convergence_time_s" lines for the ideal run, the
// rows of runs.csv for a strategy. Its vision loop is reused between the worker's runs.
JobFunction Worker(const VisibilityStudy& s, const fs::path& parts) {
  auto loops = std::make_shared<sim::VisionLoopCache>();
  return [&s, parts, loops](std::size_t job) {
    const std::size_t per = 1 + s.strategies.size();
    const StudyPose& p = s.poses[job / per];
    const std::size_t k = job % per;
    sim::RunRequest req;
    req.traces = false;
    req.loops = loops.get();
    req.scenario = k == 0 ? IdealScenario(s, p) : StrategyScenario(s, p, s.strategies[k - 1]);
    const sim::RunOutcome r = sim::RunScenario(req);
    std::string text;
    const std::string pose = PoseFields(p);
    for (const control::ModeRun& m : r.experiment.runs) {
      if (k == 0) {
        text.append(NameOf(m.mode)).append(",").append(TimeField(m.result.convergence_time_s));
        text += '\n';
      } else {
        text += ModeRow(pose, p, s.strategies[k - 1], m);
      }
    }
    io::WriteFileAtomic(PartPath(parts, job), text);
  };
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

// A number of a row (NaN where empty).
double Value(const std::vector<std::string>& f, int col) {
  double v = kNaN;
  if (!io::ParseFiniteNumber(f[col], &v)) return kNaN;
  return v;
}

// The parts, in job order: the rows of runs.csv with each mode's ideal convergence time and
// the ratio to it.
std::vector<std::vector<std::string>> JoinParts(const VisibilityStudy& s, const fs::path& parts) {
  const std::size_t per = 1 + s.strategies.size();
  std::vector<std::vector<std::string>> rows;
  for (std::size_t i = 0; i < s.poses.size(); ++i) {
    std::map<std::string, std::string> ideal;  // by mode
    for (const std::string& line : Lines(io::ReadRegularFile(PartPath(parts, i * per)))) {
      const std::vector<std::string> f = io::SplitList(line);
      PULSEVS_CHECK(f.size() == 2);
      ideal[f[0]] = f[1];
    }
    for (std::size_t k = 1; k < per; ++k) {
      for (const std::string& line : Lines(io::ReadRegularFile(PartPath(parts, i * per + k)))) {
        std::vector<std::string> f = io::SplitList(line);
        PULSEVS_CHECK(f.size() == kRunColumns.size());
        f[kIdeal] = ideal[f[kMode]];
        const double t = Value(f, kConvergence), t_ideal = Value(f, kIdeal);
        f[kRatio] = io::CsvField(t_ideal > 0.0 ? t / t_ideal : kNaN);
        rows.push_back(std::move(f));
      }
    }
  }
  return rows;
}

std::string JoinCsv(const std::vector<std::string>& fields) {
  std::string line;
  for (std::size_t i = 0; i < fields.size(); ++i) line.append(i ? "," : "").append(fields[i]);
  return line + '\n';
}

// The statistics of one source × strategy × mode.
struct Group {
  int runs = 0, successes = 0, within = 0;
  std::vector<double> border, active;                      // every run
  std::vector<double> ratio, path, extra, epsilon, delta;  // successes
};

void Add(std::vector<double>* v, double x) {
  if (std::isfinite(x)) v->push_back(x);
}

void AddRow(const std::vector<std::string>& f, Group* g) {
  ++g->runs;
  Add(&g->border, Value(f, kMinBorder));
  Add(&g->active, Value(f, kActive));
  if (f[kSuccess] != "1") return;
  ++g->successes;
  const double ratio = Value(f, kRatio);
  Add(&g->ratio, ratio);
  if (ratio <= 1.5) ++g->within;
  Add(&g->path, Value(f, kPathRatio));
  const Eigen::Vector3d r0(Value(f, kRx), Value(f, kRx + 1), Value(f, kRx + 2));
  Add(&g->extra, Value(f, kExcursion) - r0.norm());
  Add(&g->epsilon, Value(f, kEpsilon));
  Add(&g->delta, Value(f, kDelta));
}

double Median(const std::vector<double>& v) { return v.empty() ? kNaN : Percentile(v, 0.5); }
double Least(const std::vector<double>& v) {
  return v.empty() ? kNaN : *std::min_element(v.begin(), v.end());
}
double Most(const std::vector<double>& v) {
  return v.empty() ? kNaN : *std::max_element(v.begin(), v.end());
}
double Mean(const std::vector<double>& v) {
  double sum = 0.0;
  for (double x : v) sum += x;
  return v.empty() ? kNaN : sum / static_cast<double>(v.size());
}

// The numbers of a table row, kTableColumns from `runs` on.
std::vector<double> GroupNumbers(const Group& g) {
  const double n = g.successes;
  return {static_cast<double>(g.runs),
          n,
          100.0 * n / g.runs,
          Least(g.border),
          Median(g.border),
          Mean(g.active),
          Median(g.ratio),
          Most(g.ratio),
          g.successes > 0 ? g.within / n : kNaN,
          Median(g.path),
          Median(g.extra),
          Median(g.epsilon),
          Median(g.delta)};
}

std::string Short(double x, const char* format = "%.3g") {
  if (!std::isfinite(x)) return "–";
  char buf[32];
  std::snprintf(buf, sizeof buf, format, x);
  return buf;
}

std::string MarkdownHead(const VisibilityStudy& s) {
  std::string md = "# Keeping the target in view (pulsevs visibility)\n\n";
  md.append("Study ").append(s.path).append(", base ").append(s.base_path);
  md.append(", camera ").append(s.camera).append(", margin ");
  md.append(io::Num(s.base.options.visibility.margin_px)).append(" px, runs of at most ");
  md.append(io::Num(s.max_time_s)).append(" s stopped once converged.\n\n");
  md +=
      "**Success**: the run converged (status converged) with no invalid frame and every "
      "feature's true image inside the image all along (min border > 0 px). Over every run: "
      "the least distance of a feature to the image border (min and median of the runs' "
      "minima, px) and the mean fraction of ticks the constraint was active. Over the "
      "successes: the convergence ratio (convergence time over the same mode's on the "
      "unconstrained ideal run; median, max, and the fraction within 1.5x), the path ratio "
      "(camera path length over the initial distance ‖t0‖), the rotation excursion beyond the "
      "initial rotation (deg) and ε, Δ of the pulses (table convention): medians. Strategy "
      "none is the baseline.\n\n";
  md +=
      "| source | strategy | mode | runs | success | border px min / median | active | "
      "ratio median / max | ≤ 1.5x | path ratio | rot. excursion − θ0 (deg) | ε | Δ |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  return md;
}

void AppendMarkdown(const std::string& key, const std::vector<double>& x, std::string* md) {
  std::string r = "| ";
  for (char c : key) r += c == ',' ? std::string(" | ") : std::string(1, c);
  r.append(" | ").append(Short(x[0], "%.0f")).append(" | ").append(Short(x[1], "%.0f"));
  r.append(" (").append(Short(x[2], "%.1f")).append(" %) | ").append(Short(x[3]));
  r.append(" / ").append(Short(x[4])).append(" | ").append(Short(x[5]));
  r.append(" | ").append(Short(x[6])).append(" / ").append(Short(x[7]));
  r.append(" | ").append(Short(x[8])).append(" | ").append(Short(x[9]));
  r.append(" | ").append(Short(x[10] / kDegToRad)).append(" | ").append(Short(x[11]));
  r.append(" | ").append(Short(x[12])).append(" |\n");
  md->append(r);
}

struct Tables {
  std::string csv, md;
};

// visibility.csv and visibility.md: the groups in source, strategy and mode order.
Tables MakeTables(const VisibilityStudy& s, const std::vector<std::vector<std::string>>& rows) {
  Tables t{JoinCsv(kTableColumns), MarkdownHead(s)};
  for (const char* source : {"paper", "random"}) {
    for (Visibility v : s.strategies) {
      for (control::Modulation m : s.modes) {
        Group g;
        for (const auto& f : rows) {
          if (f[kSource] == source && f[kStrategy] == NameOf(v) && f[kMode] == NameOf(m)) {
            AddRow(f, &g);
          }
        }
        if (g.runs == 0) continue;
        std::string key = source;
        key.append(",").append(NameOf(v)).append(",").append(NameOf(m));
        const std::vector<double> x = GroupNumbers(g);
        t.csv += key;
        for (double y : x) t.csv.append(",").append(io::CsvField(y));
        t.csv += '\n';
        AppendMarkdown(key, x, &t.md);
      }
    }
  }
  return t;
}

// The progress line after each job: one write(2) each, so that workers' lines do not mix.
std::function<void(int)> ProgressLine(int total) {
  return [total](int n) {
    char line[96];
    std::snprintf(line, sizeof line, "\rvisibility: %d/%d runs%s", n, total,
                  n == total ? "\n" : "");
    std::fputs(line, stderr);
  };
}

}  // namespace

VisibilityReport RunVisibilityStudy(const VisibilityStudy& s, const VisibilityRunOptions& o) {
  if (const std::string p = o.Validate(); !p.empty()) throw InputError(p);
  PULSEVS_CHECK(ColumnsAgree());
  io::CheckOutputDir("visibility", o.out_dir);
  io::OutputSet out("visibility", o.out_dir);  // runs.csv, visibility.csv and .md as one set
  const fs::path parts = fs::path(out.staging()) / "parts";
  fs::create_directories(parts);
  const std::size_t jobs = s.poses.size() * (1 + s.strategies.size());
  WorkerPoolOptions pool;
  pool.workers = std::min<int>(o.jobs, static_cast<int>(jobs));
  pool.name = "visibility";
  pool.killed_note = "nothing was written";
  if (o.progress) pool.on_done = ProgressLine(static_cast<int>(jobs));
  pool.one_core_per_worker = true;
  const WorkerPoolReport done = RunWorkerPool(
      jobs, [&s, &parts] { return Worker(s, parts); }, pool);
  const std::vector<std::vector<std::string>> rows = JoinParts(s, parts);
  fs::remove_all(parts);  // not an output
  std::string csv = JoinCsv(kRunColumns);
  for (const auto& f : rows) csv += JoinCsv(f);
  const Tables t = MakeTables(s, rows);
  io::WriteFileAtomic(out.Path("runs.csv"), csv);
  io::WriteFileAtomic(out.Path("visibility.csv"), t.csv);
  io::WriteFileAtomic(out.Path("visibility.md"), t.md);
  out.Commit();
  VisibilityReport rep;
  rep.poses = static_cast<int>(s.poses.size());
  rep.jobs = static_cast<int>(jobs);
  rep.rows = static_cast<int>(rows.size());
  rep.workers = pool.workers;
  rep.wall_s = done.wall_s;
  rep.cpu_s = done.cpu_s;
  rep.table_md = t.md;
  return rep;
}

}  // namespace pulsevs::studies
