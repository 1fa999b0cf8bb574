#include "sim/scenario.h"

#include <cmath>
#include <sstream>
#include <utility>

#include "core/error.h"
#include "io/text.h"
#include "io/yaml_util.h"
#include "renderer/renderer.h"
#include "sim/vision_loop.h"

namespace pulsevs::sim {
namespace {

// target.side_m and desired_depth_m.
void LoadGeometry(const io::YamlMap& root, control::ExperimentOptions* o) {
  if (root.Has("target")) {
    const io::YamlMap t = root.GetMap("target");
    o->target_side_m = t.GetDouble("side_m", o->target_side_m);
    if (o->target_side_m <= 0)
      t.Fail("side_m", io::Expected("a positive size in m", o->target_side_m));
    t.CheckNoUnknownKeys();
  }
  o->depth_m = root.GetDouble("desired_depth_m", o->depth_m);
  if (o->depth_m <= 0)
    root.Fail("desired_depth_m", io::Expected("a positive depth in m", o->depth_m));
}

// initial: exactly one of paper_case and pose.
void LoadInitialSection(const io::YamlMap& in, ScenarioFile* s) {
  if (in.Has("paper_case") == in.Has("pose")) {
    in.Fail("paper_case",
            "give exactly one of paper_case [phi_xf, phi_yf, phi_z] (deg) or "
            "pose [tx, ty, tz, rx, ry, rz]");
  }
  if (in.Has("paper_case")) {
    const std::vector<double> a = in.GetDoubles("paper_case");
    if (a.size() != 3) in.Fail("paper_case", "expected 3 angles in degrees");
    s->paper_case = control::PaperCase{a[0], a[1], a[2]};
    if (const std::string p = control::PaperCaseProblem(*s->paper_case); !p.empty()) {
      in.Fail("paper_case", p);
    }
  } else {
    const std::vector<double> a = in.GetDoubles("pose");
    if (a.size() != 6) in.Fail("pose", "expected [tx, ty, tz, rx, ry, rz] (m, rad)");
    const std::string p = Pose::TranslationThetaUProblem({a[0], a[1], a[2]}, {a[3], a[4], a[5]});
    if (!p.empty()) in.Fail("pose", p);
    s->initial_pose = Pose::FromTranslationThetaU({a[0], a[1], a[2]}, {a[3], a[4], a[5]});
  }
  in.CheckNoUnknownKeys();
}

void LoadTimeSection(const io::YamlMap& t, control::TimeBase* time) {
  time->ts = t.GetDouble("ts", time->ts);
  time->tbar = t.GetDouble("tbar", time->tbar);
  t.CheckNoUnknownKeys();
  if (!(time->ts > 0)) t.Fail("ts", io::Expected("a positive period in s", time->ts));
  const std::string p = time->Validate();
  if (!p.empty()) t.Fail("tbar", p);
}

// control.duty_v / duty_w: 0 (tuned) or a multiple of ts/tbar in (0, 1].
double LoadDuty(const io::YamlMap& c, const char* key, int ticks_per_period) {
  const int M = ticks_per_period;
  const double d = c.GetDouble(key, 0.0);
  if (d != 0.0 && (!(d > 0.0 && d <= 1.0) || std::abs(d * M - std::round(d * M)) > 1e-9 * M)) {
    std::ostringstream os;
    os << "expected 0 (tuned) or a duty cycle in (0, 1] that is a multiple of ts/tbar = 1/" << M
       << ", got " << d;
    c.Fail(key, os.str());
  }
  return d;
}

void LoadControlSection(const io::YamlMap& c, control::ExperimentOptions* o) {
  o->lambda = c.GetDouble("lambda", o->lambda);
  if (!(o->lambda > 0)) c.Fail("lambda", io::Expected("a positive gain in 1/s", o->lambda));
  o->e_final = c.GetDouble("e_final", o->e_final);
  if (!(o->e_final > 0)) c.Fail("e_final", io::Expected("a positive threshold", o->e_final));
  const std::string q = c.GetString("quantization", "nearest");
  if (q == "nearest") {
    o->quantization = control::Quantization::kNearest;
  } else if (q == "floor") {
    o->quantization = control::Quantization::kFloor;
  } else if (q == "ceil") {
    o->quantization = control::Quantization::kCeil;
  } else {
    c.Fail("quantization", "expected nearest, floor or ceil, got '" + q + "'");
  }
  o->duty_v = LoadDuty(c, "duty_v", o->time.TicksPerPeriod());
  o->duty_w = LoadDuty(c, "duty_w", o->time.TicksPerPeriod());
  const std::string r = c.GetString("pose_refresh", "hold");
  if (!control::ParsePoseRefresh(r, &o->refresh)) {
    c.Fail("pose_refresh", "expected hold, every-tick, predict, poly1 or poly2, got '" + r + "'");
  }
  const double phase_seed = c.GetDouble("pulse_phase_seed", 0.0);
  if (!(phase_seed >= 0.0 && phase_seed <= 4294967295.0 && phase_seed == std::floor(phase_seed))) {
    c.Fail(
        "pulse_phase_seed",
        io::Expected("0 (pulses locked to the frames) or a whole seed up to 2^32 - 1", phase_seed));
  }
  o->pulse_phase_seed = static_cast<std::uint64_t>(phase_seed);
  o->latency_frames = c.GetInt("latency_frames", 0);
  if (o->latency_frames < 0 || o->latency_frames > 1000) {
    c.Fail("latency_frames", io::Expected("0 to 1000 frames", o->latency_frames));
  }
  const std::string l = c.GetString("lost_policy", "hold");
  if (!control::ParseLostPolicy(l, &o->lost)) {
    c.Fail("lost_policy", "expected hold, predict or stop, got '" + l + "'");
  }
  c.CheckNoUnknownKeys();
}

void LoadRunSection(const io::YamlMap& r, control::ExperimentOptions* o) {
  o->max_time_s = r.GetDouble("max_time_s", 0.0);
  if (o->max_time_s < 0 || o->max_time_s > 1e5) {
    r.Fail("max_time_s", io::Expected("0 (the paper's N ticks) to 1e5 s", o->max_time_s));
  }
  o->stop_on_converge = r.GetBool("stop_on_converge", false);
  o->converge_threshold = r.GetDouble("converge_threshold", 0.0);
  if (o->converge_threshold < 0) {
    r.Fail("converge_threshold",
           io::Expected("0 (2 e_final) or a positive threshold", o->converge_threshold));
  }
  r.CheckNoUnknownKeys();
}

// vision.occlude: {feature: K, from_s: T}; K is required and >= 0 (-1 means no occluder).
void LoadOcclusion(const io::YamlMap& oc, VisionSettings* vs) {
  vs->occlude_feature = oc.GetInt("feature");
  if (vs->occlude_feature < 0) {
    oc.Fail("feature", io::Expected("a feature index >= 0", vs->occlude_feature));
  }
  vs->occlude_from_s = oc.GetDouble("from_s", 0.0);
  oc.CheckNoUnknownKeys();
}

VisionSettings LoadVisionSection(const io::YamlMap& v) {
  VisionSettings vs;
  vs.target = v.GetString("target", vs.target);
  vs.camera = v.GetString("camera", vs.camera);
  vs.noise_sigma = v.GetDouble("noise_sigma", vs.noise_sigma);
  vs.blur_sigma_px = v.GetDouble("blur_sigma_px", vs.blur_sigma_px);
  vs.exposure = v.GetDouble("exposure", vs.exposure);
  vs.contrast = v.GetDouble("contrast", vs.contrast);
  vs.msaa = v.GetInt("msaa", vs.msaa);
  vs.drop_probability = v.GetDouble("drop_probability", vs.drop_probability);
  const int seed = v.GetInt("seed", 1);
  if (seed < 0) v.Fail("seed", io::Expected("a non-negative integer", seed));
  vs.seed = static_cast<std::uint64_t>(seed);
  vs.dump_images_every = v.GetInt("dump_images_every", vs.dump_images_every);
  vs.egl_platform = v.GetString("egl_platform", vs.egl_platform);
  if (v.Has("occlude")) LoadOcclusion(v.GetMap("occlude"), &vs);
  v.CheckNoUnknownKeys();
  std::string key;
  const std::string problem = ValidateVision(vs, &key);
  if (!problem.empty()) v.Fail(key, problem);
  return vs;
}

// Sim's own sanity limit of a setting that the renderer bounds only from below.
std::string AtMost(double x, double hi, const char* unit) {
  if (x <= hi) return "";
  std::string what = "at most ";
  what += io::Num(hi);
  what += unit;
  return io::Expected(what, x);
}

std::string EitherProblem(std::string first, std::string second) {
  return first.empty() ? second : first;
}

}  // namespace

ScenarioFile PaperScenario() { return ScenarioFile{}; }

std::string ValidateVision(const VisionSettings& v, std::string* key) {
  using renderer::ImageFormation;
  // Each setting on otherwise default (valid) options: the message is that setting's.
  const auto formation = [](auto set) {
    ImageFormation f;
    set(f);
    return f.Validate();
  };
  const auto loop = [](auto set) {
    VisionLoopOptions o;
    set(o);
    return o.Validate();
  };
  std::string platform;
  try {
    renderer::ParseEglPlatform(v.egl_platform);
  } catch (const InputError& e) {
    platform = e.what();
  }
  const std::pair<const char*, std::string> checks[] = {
      {"noise_sigma",
       EitherProblem(formation([&](ImageFormation& f) { f.noise_sigma = v.noise_sigma; }),
                     AtMost(v.noise_sigma, 255.0, " gray levels"))},
      {"blur_sigma_px", formation([&](ImageFormation& f) { f.blur_sigma_px = v.blur_sigma_px; })},
      {"exposure", EitherProblem(formation([&](ImageFormation& f) { f.exposure = v.exposure; }),
                                 AtMost(v.exposure, 100.0, ""))},
      {"contrast", EitherProblem(formation([&](ImageFormation& f) { f.contrast = v.contrast; }),
                                 AtMost(v.contrast, 100.0, ""))},
      {"msaa", formation([&](ImageFormation& f) { f.msaa_samples = v.msaa; })},
      {"drop_probability",
       loop([&](VisionLoopOptions& o) { o.drop_probability = v.drop_probability; })},
      {"dump_images_every",
       loop([&](VisionLoopOptions& o) { o.dump_images_every = v.dump_images_every; })},
      {"egl_platform", platform},
      {"occlude.from_s", loop([&](VisionLoopOptions& o) {
         o.occlude_feature = v.occlude_feature;
         o.occlude_from_s = v.occlude_from_s;
       })},
  };
  for (const auto& [k, problem] : checks) {
    if (problem.empty()) continue;
    if (key) *key = k;
    return problem;
  }
  return "";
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
  control::ExperimentOptions& o = s.options;
  s.name = root.GetString("name", "unnamed");
  LoadGeometry(root, &o);
  if (root.Has("initial")) LoadInitialSection(root.GetMap("initial"), &s);
  if (root.Has("time")) LoadTimeSection(root.GetMap("time"), &o.time);
  if (root.Has("control")) LoadControlSection(root.GetMap("control"), &o);
  if (root.Has("run")) LoadRunSection(root.GetMap("run"), &o);
  if (root.Has("modes")) {
    const std::string p = control::ParseModes(root.GetStrings("modes"), &o.modes);
    if (!p.empty()) root.Fail("modes", p);
  }
  if (root.Has("vision")) s.vision = LoadVisionSection(root.GetMap("vision"));
  if (root.Has("robot")) s.robot = LoadRobotSection(root.GetMap("robot"));
  root.CheckNoUnknownKeys();
  const std::string p = o.Validate();
  if (!p.empty()) throw InputError(path + ": " + p);
  return s;
}

}  // namespace pulsevs::sim
