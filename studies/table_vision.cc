#include "studies/table_vision.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "control/experiment.h"
#include "control/visibility.h"
#include "core/enum_names.h"
#include "core/error.h"
#include "io/camera_io.h"
#include "io/file.h"
#include "io/output_set.h"
#include "io/target_io.h"
#include "io/text.h"
#include "io/yaml_util.h"
#include "sim/run_scenario.h"
#include "sim/scenario.h"
#include "studies/sweep.h"
#include "studies/table.h"

namespace pulsevs::studies {

using sim::InitialPose;
using sim::LoadScenario;
using sim::ResolveCameraPath;
using sim::RunOutcome;
using sim::RunRequest;
using sim::RunScenario;
using sim::ScenarioFile;
using sim::ValidateVision;
using sim::VisionLoopCache;
using sim::VisionLoopOptions;
using sim::VisionSection;
namespace {

namespace fs = std::filesystem;

std::string CaseKey(const control::PaperCase& c) {
  return io::Num(c.phi_xf_deg) + "," + io::Num(c.phi_yf_deg) + "," + io::Num(c.phi_z_deg);
}

// The plate's tilt from the optical axis at the case's start (deg): the angle between the
// target's normal and the camera's z axis.
double StartTiltDeg(const control::PaperCase& c, const control::ExperimentOptions& o) {
  const Pose X_CT = control::PaperInitialPose(c, o.depth_m).inverse() * o.X_CsT();
  return std::acos(std::min(1.0, std::abs(X_CT.rotation()(2, 2)))) * 180.0 / M_PI;
}

// Records the first instant at which a target feature leaves the image along the ideal
// (noise-free, ideal-pose) trajectory.
class ViewCheck final : public control::TickObserver {
 public:
  ViewCheck(const PinholeCamera& cam, const std::vector<Eigen::Vector3d>& p_T, const Pose& X_CsT)
      : cam_(cam), p_T_(p_T), X_CsT_(X_CsT) {}
  void OnTick(const control::TickRecord& r) override {
    if (left_at >= 0.0) return;
    const Pose X_CT = r.X_CsC.inverse() * X_CsT_;
    for (const Eigen::Vector3d& p : p_T_) {
      const Eigen::Vector3d c = X_CT * p;
      const Eigen::Vector2d uv = cam_.ToPixel(ProjectNormalized(c));
      if (!(c.z() > 0.0) || !(uv.x() >= 0.0 && uv.x() <= cam_.width - 1.0 && uv.y() >= 0.0 &&
                              uv.y() <= cam_.height - 1.0)) {
        left_at = r.t;
        return;
      }
    }
  }
  double left_at = -1.0;

 private:
  const PinholeCamera& cam_;
  const std::vector<Eigen::Vector3d>& p_T_;
  Pose X_CsT_;
};

// The instant a case's features first leave the image on its ideal gain run; < 0: never.
double LeavesViewAt(const ScenarioFile& sc, const PinholeCamera& cam,
                    const std::vector<Eigen::Vector3d>& p_T, const control::PaperCase& c) {
  control::ExperimentOptions o = sc.options;
  o.modes = {control::Modulation::kGain};
  ViewCheck check(cam, p_T, o.X_CsT());
  control::ExperimentHooks hooks;
  hooks.observer = [&check](control::Modulation) { return &check; };
  control::RunExperiment(o, control::PaperInitialPose(c, o.depth_m), hooks);
  return check.left_at;
}

// Why a case does not start with every feature inside the image (ViewCheck's test: in front
// of the camera, pixel centre within [0, W − 1] × [0, H − 1]), or "" when it does: how many
// are out, and the farthest (a feature behind the camera first), by how many pixels.
std::string StartsOutOfView(const control::PaperCase& c, const control::ExperimentOptions& o,
                            const PinholeCamera& cam, const std::vector<Eigen::Vector3d>& p_T) {
  const Pose X_CT = control::PaperInitialPose(c, o.depth_m).inverse() * o.X_CsT();
  int out = 0, worst = -1, behind = -1;
  double worst_px = 0.0;
  Eigen::Vector2d worst_uv = Eigen::Vector2d::Zero();
  for (std::size_t j = 0; j < p_T.size(); ++j) {
    const Eigen::Vector3d p = X_CT * p_T[j];
    if (!(p.z() > 0.0)) {
      ++out;
      if (behind < 0) behind = static_cast<int>(j);
      continue;
    }
    const Eigen::Vector2d uv = cam.ToPixel(ProjectNormalized(p));
    const double d =
        std::max({-uv.x(), uv.x() - (cam.width - 1.0), -uv.y(), uv.y() - (cam.height - 1.0)});
    if (d <= 0.0) continue;
    ++out;
    if (d > worst_px) {
      worst_px = d;
      worst = static_cast<int>(j);
      worst_uv = uv;
    }
  }
  if (out == 0) return "";
  char buf[200];  // (no comma: table.csv's note is one field even to a plain split)
  const int n = std::snprintf(buf, sizeof buf,
                              "not observable: it starts out of view: %d of %zu features outside "
                              "the image",
                              out, p_T.size());
  if (behind >= 0) {
    std::snprintf(buf + n, sizeof buf - n, " (feature %d behind the camera)", behind);
  } else {
    std::snprintf(buf + n, sizeof buf - n,
                  " (feature %d is %.0f px outside it at u = %.0f v = %.0f px)", worst, worst_px,
                  worst_uv.x(), worst_uv.y());
  }
  return buf;
}

// Why a case is not run (table --vision), or "": see SelectVisionCases.
std::string NotRunReason(const ScenarioFile& sc, const PinholeCamera& cam,
                         const std::vector<Eigen::Vector3d>& p_T, const control::PaperCase& c) {
  const double tilt = StartTiltDeg(c, sc.options);
  char buf[120];
  if (sc.options.visibility.strategy != control::Visibility::kNone) {
    std::string why = StartsOutOfView(c, sc.options, cam, p_T);
    if (tilt > kMaxObservableTiltDeg) {
      std::snprintf(buf, sizeof buf, "the plate starts %.0f deg off the optical axis", tilt);
      why += why.empty() ? "not observable: " : "; ";
      why += buf;
    }
    return why;
  }
  if (tilt > kMaxObservableTiltDeg) {
    std::snprintf(buf, sizeof buf, "not observable: the plate starts %.0f deg off the optical axis",
                  tilt);
    return buf;
  }
  if (const double t_out = LeavesViewAt(sc, cam, p_T, c); t_out >= 0.0) {
    std::snprintf(buf, sizeof buf,
                  "not observable: its features leave this camera's image at t = %.2f s", t_out);
    return buf;
  }
  return "";
}

struct Stat {
  std::vector<double> v;
  void Add(const std::string& x) {
    double d;
    if (io::ParseFiniteNumber(x, &d)) v.push_back(d);
  }
  std::string Mean() const {
    if (v.empty()) return "";
    double s = 0.0;
    for (double x : v) s += x;
    return io::Num(s / v.size());
  }
  std::string Min() const {
    return v.empty() ? "" : io::Num(*std::min_element(v.begin(), v.end()));
  }
  std::string Max() const {
    return v.empty() ? "" : io::Num(*std::max_element(v.begin(), v.end()));
  }
};

constexpr const char* kColumns[] = {"epsilon_table",           "delta_table",
                                    "epsilon_table_estimated", "delta_table_estimated",
                                    "epsilon_table_vs_ideal",  "delta_table_vs_ideal"};

struct Cell {
  std::map<std::string, Stat> stats;  // by column of results.csv
  long frames = 0, invalid = 0;
  int runs = 0, converged = 0;
};

// results.csv of the sweep, by case and mode.
std::map<std::string, Cell> ReadRuns(const std::string& path) {
  std::stringstream in(io::ReadRegularFile(path));
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> head = io::SplitList(line);
  auto col = [&head](const std::string& name) {
    const auto it = std::find(head.begin(), head.end(), name);
    PULSEVS_CHECK(it != head.end());
    return static_cast<std::size_t>(it - head.begin());
  };
  std::map<std::string, Cell> cells;
  while (std::getline(in, line)) {
    const std::vector<std::string> f = io::SplitList(line);
    if (f.size() != head.size()) continue;
    const std::string key = f[col("phi_xf_deg")] + "," + f[col("phi_yf_deg")] + "," +
                            f[col("phi_z_deg")] + "," + f[col("mode")];
    Cell& c = cells[key];
    for (const char* k : kColumns) c.stats[k].Add(f[col(k)]);
    c.frames += std::atol(f[col("frames")].c_str());
    c.invalid += std::atol(f[col("frames_invalid")].c_str());
    c.stats["convergence_time_s"].Add(f[col("convergence_time_s")]);
    c.converged += f[col("status")] == "converged";
    ++c.runs;
  }
  return cells;
}

// The ideal table's ε and Δ by "case,mode".
std::map<std::string, std::pair<std::string, std::string>> IdealValues(const ScenarioFile& sc) {
  ScenarioFile ideal = sc;
  ideal.vision.reset();
  ideal.options.visibility.strategy = control::Visibility::kNone;  // the unconstrained values
  std::stringstream in(MakePaperTable(ideal, false).csv);
  std::string line;
  std::getline(in, line);  // phi_xf_deg,phi_yf_deg,phi_z_deg,ratio,mode,epsilon,delta,n_ticks
  std::map<std::string, std::pair<std::string, std::string>> out;
  while (std::getline(in, line)) {
    const std::vector<std::string> f = io::SplitList(line);
    if (f.size() >= 7) out[f[0] + "," + f[1] + "," + f[2] + "," + f[4]] = {f[5], f[6]};
  }
  return out;
}

std::string Short(const std::string& num) {
  double d;
  if (!io::ParseFiniteNumber(num, &d)) return "–";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", d);
  return buf;
}

// (Rows are built by appending: GCC 12 -O3 warns falsely, -Wrestrict, on "literal" + string.)
void Put(std::string* out, std::initializer_list<std::string_view> parts) {
  for (std::string_view p : parts) out->append(p);
}

// With a visibility strategy: the CSV's visibility, converged, convergence_time_s_mean and
// the markdown's converged and t conv columns of one row (nothing for a case not run).
void AppendConstrained(const std::string& strategy, const Cell& cell, bool run, VisionTable* t) {
  const std::string t_conv =
      cell.stats.count("convergence_time_s") ? cell.stats.at("convergence_time_s").Mean() : "";
  Put(&t->csv, {",", strategy, ",", std::to_string(cell.converged), ",", t_conv});
  std::string converged = "–";
  if (run) {
    converged = std::to_string(cell.converged);
    Put(&converged, {" of ", std::to_string(cell.runs)});
  }
  Put(&t->markdown, {" | ", converged, " | ", Short(t_conv)});
}

// One row of each table; `strategy` "" without a visibility strategy (today's columns).
void AppendRow(const control::PaperCase& c, const char* mode,
               const std::map<std::string, Cell>& cells,
               const std::map<std::string, std::pair<std::string, std::string>>& ideal,
               const std::map<std::string, std::string>& note, const std::string& strategy,
               VisionTable* t) {
  const std::string ck = CaseKey(c);
  std::string key = ck;
  Put(&key, {",", mode});
  const auto id = ideal.count(key) ? ideal.at(key) : std::pair<std::string, std::string>();
  const std::string why = note.count(ck) ? note.at(ck) : "";
  const Cell cell = cells.count(key) ? cells.at(key) : Cell{};
  const auto stat = [&cell](const char* k) {
    return cell.stats.count(k) ? cell.stats.at(k) : Stat{};
  };
  Put(&t->csv, {key, ",", std::to_string(cell.runs), ",", id.first, ",", id.second});
  for (const char* k : kColumns) {
    const Stat s = stat(k);
    Put(&t->csv, {",", s.Mean(), ",", s.Min(), ",", s.Max()});
  }
  Put(&t->csv, {",", std::to_string(cell.frames), ",", std::to_string(cell.invalid), ","});
  if (!why.empty()) Put(&t->csv, {"\"", why, "\""});
  const Stat et = stat("epsilon_table");
  std::string true_eps = "–", frames = "–";
  if (why.empty()) {
    true_eps = Short(et.Mean());
    Put(&true_eps, {" (", Short(et.Min()), "–", Short(et.Max()), ")"});
    frames = std::to_string(cell.invalid);
    Put(&frames, {" of ", std::to_string(cell.frames)});
  }
  Put(&t->markdown, {"| (",  ck,
                     ") | ", mode,
                     " | ",  Short(id.first),
                     " | ",  true_eps,
                     " | ",  Short(stat("epsilon_table_estimated").Mean()),
                     " | ",  Short(stat("epsilon_table_vs_ideal").Mean()),
                     " | ",  Short(id.second),
                     " | ",  Short(stat("delta_table").Mean()),
                     " | ",  frames,
                     " | ",  why});
  if (!strategy.empty()) AppendConstrained(strategy, cell, why.empty(), t);
  t->csv += '\n';
  t->markdown += " |\n";
}

std::string StudyYaml(const std::string& base, const std::vector<control::PaperCase>& cases,
                      int seeds) {
  std::string y = "# Written by pulsevs table --vision.\nbase: ";
  Put(&y, {base, "\ngrid:\n  cases: ["});
  for (std::size_t i = 0; i < cases.size(); ++i) Put(&y, {i ? ", [" : "[", CaseKey(cases[i]), "]"});
  Put(&y,
      {"]\n  modes: [gain, pwm, pfm]\n  seeds: {first: 1, count: ", std::to_string(seeds), "}\n"});
  return y;
}

}  // namespace

VisionCaseSelection SelectVisionCases(const ScenarioFile& sc, const PinholeCamera& cam,
                                      const std::vector<Eigen::Vector3d>& p_T) {
  VisionCaseSelection s;
  for (const control::PaperCase& c : control::PaperTableCases()) {
    if (std::string why = NotRunReason(sc, cam, p_T, c); !why.empty()) {
      s.note[CaseKey(c)] = std::move(why);
    } else if (std::none_of(s.run.begin(), s.run.end(),
                            [&](const auto& r) { return CaseKey(r) == CaseKey(c); })) {
      s.run.push_back(c);
    }
  }
  return s;
}

std::string VisionTableOptions::Validate() const {
  if (seeds < 1 || seeds > 1000) return "--seeds: expected 1 to 1000, got " + std::to_string(seeds);
  if (jobs < 1 || jobs > 256) return "--jobs: expected 1 to 256, got " + std::to_string(jobs);
  if (out_dir.empty()) return "table --vision needs --out DIR (the runs are kept there)";
  return "";
}

namespace {

// DIR's entries, if there, are what they seem: no symbolic link (DIR/runs linked elsewhere
// would have the sweep write out of DIR).
void CheckTableDir(const std::string& dir) {
  for (const char* rel : {"runs", "study.yaml", "table.csv", "table.md"}) {
    io::CheckNoLinkBelow("table --vision", dir, rel);
  }
}

// The study of DIR/runs. With DIR/runs there (a resumption) DIR/study.yaml must already hold
// this very study: the folder is accepted (by this and then by the sweep's own checks)
// before anything is written. A new folder's study is checked (loaded) from a staging
// folder and written to DIR/study.yaml only once it loads.
Study TableStudy(const VisionTableOptions& o, const std::string& text) {
  const std::string study = o.out_dir + "/study.yaml";
  std::error_code ec;
  if (fs::exists(fs::symlink_status(o.out_dir + "/runs", ec))) {
    std::string old;
    try {
      old = io::ReadRegularFile(study);
    } catch (const InputError& e) {
      throw InputError("table --vision: --out " + o.out_dir + ": has runs/ but " + e.what() +
                       " (not a folder of table --vision)");
    }
    if (old != text) {
      throw InputError("table --vision: " + study +
                       ": holds another study than this command's (its runs were made with "
                       "other --seeds, --scenario or cases); give the same options or a new --out");
    }
    return LoadStudy(study);
  }
  Study s;
  {
    io::OutputSet staged("table --vision", o.out_dir);
    io::WriteFileAtomic(staged.Path("study.yaml"), text);
    s = LoadStudy(staged.Path("study.yaml"));
  }                // (abandoned: the staging folder goes)
  s.path = study;  // as if loaded from DIR/study.yaml: the same bytes (sweep.json names it)
  for (StudyInput& in : s.inputs) {
    if (in.role == "study") in.path = study;
  }
  fs::create_directories(o.out_dir);
  io::WriteFileAtomic(study, text);
  return s;
}

// The line above the markdown table that names the visibility strategy ("" with none).
std::string StrategyLine(const ScenarioFile& sc) {
  const control::VisibilityOptions& v = sc.options.visibility;
  if (v.strategy == control::Visibility::kNone) return "";
  const std::string camera = v.camera.empty() ? sc.vision->camera : v.camera;
  std::string run_length = "the paper's N ticks (run.max_time_s 0)";
  if (sc.options.max_time_s > 0) run_length = io::Num(sc.options.max_time_s) + " s";
  std::string line;
  Put(&line, {"Visibility constraint: ", NameOf(v.strategy), " (control.visibility), margin ",
              io::Num(v.margin_px), " px in the image of ", camera,
              ". Every case whose features all start in the image is run; ε ideal and Δ ideal "
              "are the unconstrained ideal-pose values; converged: runs within the threshold at "
              "the end of ",
              run_length, ", t conv their mean convergence time.\n\n"});
  return line;
}

VisionTable MakeTable(const std::map<std::string, Cell>& cells, const ScenarioFile& sc,
                      const std::map<std::string, std::string>& note) {
  const auto ideal = IdealValues(sc);
  const std::string line = StrategyLine(sc);
  const std::string strategy = line.empty() ? "" : NameOf(sc.options.visibility.strategy);
  VisionTable t;
  t.csv = "phi_xf_deg,phi_yf_deg,phi_z_deg,mode,seeds,epsilon_ideal,delta_ideal";
  for (const char* k : kColumns) {
    for (const char* s : {"_mean", "_min", "_max"}) t.csv.append(",").append(k).append(s);
  }
  t.csv += ",frames,frames_invalid,note";
  if (!strategy.empty()) t.csv += ",visibility,converged,convergence_time_s_mean";
  t.csv += '\n';
  t.markdown = line;
  t.markdown +=
      "| case | mode | ε ideal | ε true (min–max) | ε estimated | ε vs ideal gain | Δ ideal | "
      "Δ true | invalid frames | note |";
  if (!strategy.empty()) t.markdown += " converged | t conv (s) |";
  t.markdown += "\n|---|---|---|---|---|---|---|---|---|---|";
  if (!strategy.empty()) t.markdown += "---|---|";
  t.markdown += '\n';
  for (const control::PaperCase& c : control::PaperTableCases()) {
    for (const char* mode : {"pwm", "pfm"}) {
      AppendRow(c, mode, cells, ideal, note, strategy, &t);
    }
  }
  return t;
}

}  // namespace

VisionTable RunVisionTable(const VisionTableOptions& o) {
  if (const std::string p = o.Validate(); !p.empty()) throw InputError(p);
  const std::string path =
      o.scenario.empty() ? io::AssetsRoot() + "/scenarios/paper-vision.yaml" : o.scenario;
  const ScenarioFile sc = LoadScenario(path);
  if (!sc.vision) throw InputError(path + ": vision: table --vision needs a vision section");
  const PinholeCamera cam = io::LoadCamera(ResolveCameraPath(sc.vision->camera));
  const std::vector<Eigen::Vector3d> p_T = io::LoadTarget(sc.vision->target).target.Points();
  const VisionCaseSelection cases = SelectVisionCases(sc, cam, p_T);
  io::CheckOutputDir("table --vision", o.out_dir);
  CheckTableDir(o.out_dir);
  const Study study =
      TableStudy(o, StudyYaml(fs::absolute(path).lexically_normal().string(), cases.run, o.seeds));
  SweepOptions so;
  so.out_dir = o.out_dir + "/runs";
  so.jobs = o.jobs;
  so.resume = fs::exists(so.out_dir);
  RunSweep(study, so);
  const std::string results = so.out_dir + "/results.csv";
  if (const std::string why = io::NotCommittedReason(results); !why.empty()) {
    throw std::runtime_error("table --vision: " + results + ": " + why);
  }
  const VisionTable t = MakeTable(ReadRuns(results), sc, cases.note);
  io::OutputSet out("table --vision", o.out_dir);  // table.csv and table.md as one set
  io::WriteFileAtomic(out.Path("table.csv"), t.csv);
  io::WriteFileAtomic(out.Path("table.md"), t.markdown);
  out.Commit();
  return t;
}

}  // namespace pulsevs::studies
