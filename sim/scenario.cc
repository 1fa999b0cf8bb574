#include "sim/scenario.h"

#include <cmath>
#include <sstream>

#include "core/error.h"
#include "io/yaml_util.h"

namespace pulsevs::sim {

ScenarioFile PaperScenario() { return ScenarioFile{}; }

std::vector<double> ParseNumberList(const std::string& text, std::size_t count,
                                    const std::string& what) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      const double v = std::stod(item, &used);
      if (used != item.size() || !std::isfinite(v)) throw std::invalid_argument(item);
      out.push_back(v);
    } catch (const std::exception&) {
      throw InputError(what + ": '" + item + "' is not a finite number (in '" + text + "')");
    }
  }
  if (out.size() != count) {
    throw InputError(what + ": expected " + std::to_string(count) +
                     " comma-separated numbers, got '" + text + "'");
  }
  return out;
}

ScenarioFile LoadScenario(const std::string& path) {
  const io::YamlMap root = io::YamlMap::LoadFile(path);
  ScenarioFile s;
  s.path = path;
  control::ExperimentOptions& o = s.options;
  s.name = root.GetString("name", "unnamed");
  if (root.Has("target")) {
    const io::YamlMap t = root.GetMap("target");
    o.target_side_m = t.GetDouble("side_m", o.target_side_m);
    if (o.target_side_m <= 0) t.Fail("side_m", "expected a positive size in m, got " +
                                                  std::to_string(o.target_side_m));
    t.CheckNoUnknownKeys();
  }
  o.depth_m = root.GetDouble("desired_depth_m", o.depth_m);
  if (o.depth_m <= 0) {
    root.Fail("desired_depth_m", "expected a positive depth in m, got " + std::to_string(o.depth_m));
  }
  if (root.Has("initial")) {
    const io::YamlMap in = root.GetMap("initial");
    if (in.Has("paper_case") == in.Has("pose")) {
      in.Fail("paper_case", "give exactly one of paper_case [phi_xf, phi_yf, phi_z] (deg) or "
                            "pose [tx, ty, tz, rx, ry, rz]");
    }
    if (in.Has("paper_case")) {
      const std::vector<double> a = in.GetDoubles("paper_case");
      if (a.size() != 3) in.Fail("paper_case", "expected 3 angles in degrees");
      s.paper_case = control::PaperCase{a[0], a[1], a[2]};
    } else {
      const std::vector<double> a = in.GetDoubles("pose");
      if (a.size() != 6) in.Fail("pose", "expected [tx, ty, tz, rx, ry, rz] (m, rad)");
      s.initial_pose = Pose::FromTranslationThetaU({a[0], a[1], a[2]}, {a[3], a[4], a[5]});
    }
    in.CheckNoUnknownKeys();
  }
  if (root.Has("time")) {
    const io::YamlMap t = root.GetMap("time");
    o.time.ts = t.GetDouble("ts", o.time.ts);
    o.time.tbar = t.GetDouble("tbar", o.time.tbar);
    t.CheckNoUnknownKeys();
    if (!(o.time.ts > 0)) t.Fail("ts", "expected a positive period in s, got " + std::to_string(o.time.ts));
    const std::string p = o.time.Validate();
    if (!p.empty()) t.Fail("tbar", p);
  }
  if (root.Has("control")) {
    const io::YamlMap c = root.GetMap("control");
    o.lambda = c.GetDouble("lambda", o.lambda);
    if (!(o.lambda > 0)) c.Fail("lambda", "expected a positive gain in 1/s, got " + std::to_string(o.lambda));
    o.e_final = c.GetDouble("e_final", o.e_final);
    if (!(o.e_final > 0)) c.Fail("e_final", "expected a positive threshold, got " + std::to_string(o.e_final));
    const std::string q = c.GetString("quantization", "nearest");
    if (q == "nearest") o.quantization = control::Quantization::kNearest;
    else if (q == "floor") o.quantization = control::Quantization::kFloor;
    else if (q == "ceil") o.quantization = control::Quantization::kCeil;
    else c.Fail("quantization", "expected nearest, floor or ceil, got '" + q + "'");
    const int M = o.time.TicksPerPeriod();
    for (const char* key : {"duty_v", "duty_w"}) {
      const double d = c.GetDouble(key, 0.0);
      if (d != 0.0 && (!(d > 0.0 && d <= 1.0) ||
                       std::abs(d * M - std::round(d * M)) > 1e-9 * M)) {
        std::ostringstream os;
        os << "expected 0 (tuned) or a duty cycle in (0, 1] that is a multiple of ts/tbar = 1/"
           << M << ", got " << d;
        c.Fail(key, os.str());
      }
      (std::string(key) == "duty_v" ? o.duty_v : o.duty_w) = d;
    }
    const std::string r = c.GetString("pose_refresh", "hold");
    if (!control::ParsePoseRefresh(r, &o.refresh)) {
      c.Fail("pose_refresh", "expected hold, every-tick or predict, got '" + r + "'");
    }
    o.latency_frames = c.GetInt("latency_frames", 0);
    if (o.latency_frames < 0 || o.latency_frames > 1000) {
      c.Fail("latency_frames", "expected 0 to 1000 frames, got " + std::to_string(o.latency_frames));
    }
    const std::string l = c.GetString("lost_policy", "hold");
    if (!control::ParseLostPolicy(l, &o.lost)) {
      c.Fail("lost_policy", "expected hold, predict or stop, got '" + l + "'");
    }
    c.CheckNoUnknownKeys();
  }
  if (root.Has("run")) {
    const io::YamlMap r = root.GetMap("run");
    o.max_time_s = r.GetDouble("max_time_s", 0.0);
    if (o.max_time_s < 0 || o.max_time_s > 1e5) {
      r.Fail("max_time_s", "expected 0 (the paper's N ticks) to 1e5 s, got " + std::to_string(o.max_time_s));
    }
    o.stop_on_converge = r.GetBool("stop_on_converge", false);
    o.converge_threshold = r.GetDouble("converge_threshold", 0.0);
    if (o.converge_threshold < 0) {
      r.Fail("converge_threshold", "expected 0 (2 e_final) or a positive threshold, got " +
                                       std::to_string(o.converge_threshold));
    }
    r.CheckNoUnknownKeys();
  }
  if (root.Has("modes")) {
    o.modes.clear();
    for (const std::string& m : root.GetStrings("modes")) {
      control::Modulation mod;
      if (!control::ParseModulation(m, &mod)) {
        root.Fail("modes", "expected gain, pwm, pfm or pfm-grid, got '" + m + "'");
      }
      o.modes.push_back(mod);
    }
    if (o.modes.empty()) root.Fail("modes", "expected at least one mode");
  }
  if (root.Has("vision")) {
    const io::YamlMap v = root.GetMap("vision");
    VisionSettings vs;
    vs.target = v.GetString("target", vs.target);
    vs.camera = v.GetString("camera", vs.camera);
    auto nonneg = [&](const char* key, double fallback, double hi) {
      const double x = v.GetDouble(key, fallback);
      if (x < 0.0 || x > hi) {
        std::ostringstream os;
        os << "expected a value in [0, " << hi << "], got " << x;
        v.Fail(key, os.str());
      }
      return x;
    };
    vs.noise_sigma = nonneg("noise_sigma", 0.0, 255.0);
    vs.blur_sigma_px = nonneg("blur_sigma_px", 0.0, 20.0);
    vs.exposure = nonneg("exposure", 1.0, 100.0);
    vs.contrast = nonneg("contrast", 1.0, 100.0);
    vs.msaa = v.GetInt("msaa", 0);
    if (vs.msaa != 0 && vs.msaa != 1 && vs.msaa != 2 && vs.msaa != 4 && vs.msaa != 8) {
      v.Fail("msaa", "expected 0, 1, 2, 4 or 8 samples, got " + std::to_string(vs.msaa));
    }
    vs.drop_probability = v.GetDouble("drop_probability", 0.0);
    if (!(vs.drop_probability >= 0.0 && vs.drop_probability < 1.0)) {
      v.Fail("drop_probability", "expected a probability in [0, 1), got " +
                                     std::to_string(vs.drop_probability));
    }
    const int seed = v.GetInt("seed", 1);
    if (seed < 0) v.Fail("seed", "expected a non-negative integer, got " + std::to_string(seed));
    vs.seed = static_cast<std::uint64_t>(seed);
    vs.dump_images_every = v.GetInt("dump_images_every", 0);
    if (vs.dump_images_every < 0) {
      v.Fail("dump_images_every", "expected 0 (off) or a frame count, got " +
                                      std::to_string(vs.dump_images_every));
    }
    vs.egl_platform = v.GetString("egl_platform", "auto");
    if (vs.egl_platform != "auto" && vs.egl_platform != "surfaceless" &&
        vs.egl_platform != "device") {
      v.Fail("egl_platform", "expected auto, surfaceless or device, got '" + vs.egl_platform + "'");
    }
    if (v.Has("occlude")) {
      const io::YamlMap oc = v.GetMap("occlude");
      vs.occlude_feature = oc.GetInt("feature");
      if (vs.occlude_feature < 0) {
        oc.Fail("feature", "expected a feature index >= 0, got " + std::to_string(vs.occlude_feature));
      }
      vs.occlude_from_s = oc.GetDouble("from_s", 0.0);
      if (vs.occlude_from_s < 0) {
        oc.Fail("from_s", "expected a time >= 0 s, got " + std::to_string(vs.occlude_from_s));
      }
      oc.CheckNoUnknownKeys();
    }
    v.CheckNoUnknownKeys();
    s.vision = vs;
  }
  if (root.Has("robot")) s.robot = LoadRobotSection(root.GetMap("robot"));
  root.CheckNoUnknownKeys();
  const std::string p = o.Validate();
  if (!p.empty()) throw InputError(path + ": " + p);
  return s;
}

}  // namespace pulsevs::sim
