#include "sim/scenario.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <utility>

#include "control/gain_tuning.h"
#include "control/pbvs.h"
#include "core/error.h"
#include "io/camera_io.h"
#include "io/text.h"
#include "io/yaml_archive.h"
#include "io/yaml_util.h"
#include "sim/run_scenario.h"

namespace pulsevs::sim {
namespace {

// What the definitions cannot say alone: exactly one initial pose, tbar a multiple of ts,
// duty cycles multiples of ts/tbar.
void CheckInitial(const io::YamlMap& root, const ScenarioFile& s) {
  if (!root.Has("initial")) return;
  const io::YamlMap in = root.GetMap("initial");
  if (s.paper_case.has_value() == s.initial_pose.has_value()) {
    in.Fail("paper_case",
            "give exactly one of paper_case [phi_xf, phi_yf, phi_z] (deg) or "
            "pose [tx, ty, tz, rx, ry, rz]");
  }
}

void CheckDuty(const io::YamlMap& c, const char* key, double d, int M) {
  if (d != 0.0 && std::abs(d * M - std::round(d * M)) > 1e-9 * M) {
    std::ostringstream os;
    os << "expected 0 (tuned) or a duty cycle in (0, 1] that is a multiple of ts/tbar = 1/" << M
       << ", got " << d;
    c.Fail(key, os.str());
  }
}

void CheckClocksAndDuties(const io::YamlMap& root, const control::ExperimentOptions& o) {
  if (root.Has("time")) {
    const std::string p = o.time.Validate();
    if (!p.empty()) root.GetMap("time").Fail("tbar", p);
  }
  if (root.Has("control")) {
    const io::YamlMap c = root.GetMap("control");
    CheckDuty(c, "duty_v", o.duty_v, o.time.TicksPerPeriod());
    CheckDuty(c, "duty_w", o.duty_w, o.time.TicksPerPeriod());
  }
}

// The ticks of each mode's run: max_time_s, or the paper's N (eq. 15) from the initial pose.
double RunTicks(const ScenarioFile& s) {
  const control::ExperimentOptions& o = s.options;
  if (o.max_time_s > 0.0) return std::round(o.max_time_s / o.time.ts);
  const control::ErrorNorms e0 = control::ErrorNormsOf(InitialPose(s));
  const control::GainTuningOptions g{o.lambda, o.e_final, o.time.ts, o.time.TicksPerPeriod(),
                                     o.quantization};
  return control::TuneGains(e0.translation_m, e0.rotation_rad, g).n_ticks;
}

// What only the camera file can tell, before any run: its image under the vision settings
// fits the frame memory bound (the camera's own errors name its file).
void CheckVisionCamera(const io::YamlMap& root, const VisionSection& v) {
  const std::string path = ResolveCameraPath(v.camera);
  const PinholeCamera cam = io::LoadCamera(path);
  if (const std::string p = v.loop.formation.FrameProblem(cam.width, cam.height); !p.empty()) {
    root.GetMap("vision").Fail("camera", path + ": " + p);
  }
}

// The camera that bounds the features (named: loaded now, so that a study refuses it before
// anything runs), and the rules that need it: the margin leaves a window, γ T̄ ≤ 1.
void CheckVisibility(const io::YamlMap& root, const ScenarioFile& s) {
  const control::VisibilityOptions& v = s.options.visibility;
  if (v.camera.empty() && v.strategy == control::Visibility::kNone) return;
  PinholeCamera cam;
  try {
    const std::string which = !v.camera.empty() ? v.camera
                              : s.vision        ? s.vision->camera
                                                : "default-640x480";
    cam = io::LoadCamera(ResolveCameraPath(which));
  } catch (const InputError& e) {
    if (v.camera.empty()) throw;  // the vision section's, named as its own
    root.GetMap("control").Fail("visibility_camera", e.what());
  }
  if (v.strategy == control::Visibility::kNone) return;
  std::string key;
  const std::string p = v.ValidateFor(cam, s.options.time.tbar, &key);
  if (!p.empty()) root.GetMap("control").Fail(key.c_str(), p);
}

// speedj sends one set-point per control tick: PFM's pulses at k·T̄/n fall between them.
void CheckSpeedjModes(const io::YamlMap& root, const ScenarioFile& s) {
  if (!s.robot || s.robot->plant.arm.drive != robot::DriveMode::kSpeedj) return;
  const std::vector<control::Modulation>& m = s.options.modes;
  if (std::find(m.begin(), m.end(), control::Modulation::kPfm) == m.end()) return;
  root.Fail("modes",
            "pfm with robot.drive.mode speedj: off-grid pulses cannot be sent over RTDE; use "
            "pfm-grid");
}

// The filter gives the controller its estimate at each period's start (hold) or every tick
// (predict); the polynomial holds and every-tick capture have their own.
void CheckFilter(const io::YamlMap& root, const ScenarioFile& s) {
  if (!s.vision || s.vision->loop.filter != FilterKind::kEkf) return;
  const control::PoseRefresh r = s.options.refresh;
  if (r == control::PoseRefresh::kHold || r == control::PoseRefresh::kPredict) return;
  root.GetMap("vision").Fail("filter", std::string("ekf with control.pose_refresh ") + NameOf(r) +
                                           ": expected pose_refresh hold or predict");
}

}  // namespace

ScenarioFile PaperScenario() { return ScenarioFile{}; }

std::string ValidateVision(const VisionSection& v, std::string* key) {
  return settings::Problem(v, key);
}

Pose InitialPose(const ScenarioFile& s) {
  if (s.paper_case) return control::PaperInitialPose(*s.paper_case, s.options.depth_m);
  if (s.initial_pose) return *s.initial_pose;
  return control::PaperInitialPose(control::PaperCase{10, 10, 180}, s.options.depth_m);
}

std::vector<double> ParseNumberList(const std::string& text, std::size_t count,
                                    const std::string& what) {
  std::vector<double> out;
  std::string problem = io::ParseFiniteNumbers(io::SplitList(text), &out);
  if (problem.empty() && out.size() != count) {
    problem = "expected ";
    problem += std::to_string(count);
    problem += " comma-separated numbers";
  }
  if (problem.empty()) return out;
  std::string message = what;
  message += ": ";
  message += problem;
  message += " (in '";
  message += text;
  message += "')";
  throw InputError(message);
}

ScenarioFile LoadScenario(const std::string& path) { return LoadScenario(path, {}); }

ScenarioFile LoadScenario(const std::string& path,
                          const std::vector<std::pair<std::string, std::string>>& overrides) {
  const io::YamlMap root = io::YamlMap::LoadFile(path, overrides);
  ScenarioFile s;
  s.path = path;
  s.name = "unnamed";
  {
    io::YamlReadArchive a(root);
    s.Serialize(&a);
    a.Finish();
  }
  root.CheckNoUnknownKeys();
  CheckInitial(root, s);
  CheckClocksAndDuties(root, s.options);
  const std::string p = s.options.Validate();
  if (!p.empty()) throw InputError(path + ": " + p);
  if (s.robot) {
    const RobotRunSize run{s.options.time.ts, RunTicks(s),
                           static_cast<int>(s.options.modes.size())};
    CheckRobotSection(root.GetMap("robot"), run, &*s.robot);
    CheckSpeedjModes(root, s);
  }
  if (s.vision) CheckVisionCamera(root, *s.vision);
  CheckVisibility(root, s);
  CheckFilter(root, s);
  return s;
}

}  // namespace pulsevs::sim
