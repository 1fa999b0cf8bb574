#include "studies/sweep_study.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>
#include <system_error>

#include "core/error.h"
#include "core/settings.h"
#include "io/camera_io.h"
#include "io/file.h"
#include "io/png_io.h"
#include "io/target_io.h"
#include "io/text.h"
#include "io/yaml_util.h"
#include "sim/run_scenario.h"
#include "studies/sweep_internal.h"

namespace pulsevs::studies {

using sim::LoadScenario;
using sim::ResolveCameraPath;
using sim::ScenarioFile;
using sim::ValidateVision;
using sim::VisionLoopOptions;
using sim::VisionSection;

namespace {

// The case's angles (deg), joined by `sep`.
std::string JoinAngles(const control::PaperCase& c, const std::string& sep) {
  return io::Num(c.phi_xf_deg) + sep + io::Num(c.phi_yf_deg) + sep + io::Num(c.phi_z_deg);
}

}  // namespace

namespace internal {

// FNV-1a, 64 bits, as 16 hex digits.
std::string Fnv1a(const std::string& s) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : s) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

// The grid point's fields: the case (3 fields, empty for an explicit pose) and the rest.
std::string CaseFields(const GridPoint& p) {
  if (!p.paper_case) return ",,";
  return JoinAngles(*p.paper_case, ",");
}
std::string ImageFields(const GridPoint& p) {
  std::string s;
  for (double v : p.values) {
    s += io::Num(v);
    s += ',';
  }
  s += std::to_string(p.seed);
  return s;
}

// One line per grid point: what the run depends on (besides the base scenario).
std::string GridLine(const GridPoint& p) {
  std::string s = RunId(p.index);
  s += ',';
  s += CaseFields(p);
  s += ',';
  s += ImageFields(p);
  return s;
}

}  // namespace internal

namespace {

namespace fs = std::filesystem;

using internal::Fnv1a;
using internal::GridLine;

// grid.<key>: a non-empty list of distinct finite numbers; absent: {fallback}. Their
// bounds are checked per grid point, as a run checks them (CheckGridPoints).
std::vector<double> NumberAxis(const io::YamlMap& g, const std::string& key, double fallback) {
  if (!g.Has(key)) {
    g.GetDouble(key, 0.0);  // marks the key as read
    return {fallback};
  }
  const std::vector<double> v = g.GetDoubles(key);
  if (v.empty()) g.Fail(key, "expected a non-empty list of numbers, got []");
  std::set<double> seen;
  for (double x : v) {
    if (seen.insert(x).second) continue;
    std::string msg = "duplicate value ";
    msg += io::Num(x);
    g.Fail(key, msg);
  }
  return v;
}

bool IsWholeNumber(double x) { return std::floor(x) == x; }

std::uint64_t ToSeed(const io::YamlMap& g, const std::string& key, double x) {
  if (!IsWholeNumber(x) || x < 0 || x > 2147483647.0) {
    g.Fail(key, io::Expected("non-negative integer seeds up to 2147483647", x));
  }
  return static_cast<std::uint64_t>(x);
}

std::string CaseText(const control::PaperCase& c) {
  std::string s = "[";
  s += JoinAngles(c, ", ");
  s += ']';
  return s;
}

// Steps of LoadStudy.

// base: the scenario, relative to the study file, loaded (and so checked) now.
void LoadBase(const io::YamlMap& root, Study* s) {
  const std::string base_rel = root.GetString("base");
  fs::path bp(base_rel);
  if (bp.is_relative()) bp = fs::path(s->path).parent_path() / bp;
  s->base_path = bp.lexically_normal().string();
  if (const std::string why = io::NotARegularFile(s->base_path); !why.empty()) {
    root.Fail("base",
              "the scenario file '" + base_rel + "' (resolved to " + s->base_path + "): " + why);
  }
  try {
    s->base = LoadScenario(s->base_path);
  } catch (const InputError& e) {
    root.Fail("base", e.what());  // the study, then the base's file, key and value
  }
  s->base.path = s->base_path;
}

// Element `i` of grid.cases: [phi_xf, phi_yf, phi_z] in degrees.
control::PaperCase ParseCase(const io::YamlMap& g, const YAML::Node& e, std::size_t i) {
  std::vector<std::string> items;
  bool ok = e.IsSequence() && e.size() == 3;
  for (std::size_t k = 0; ok && k < 3; ++k) {
    ok = e[k].IsScalar();
    if (ok) items.push_back(e[k].Scalar());
  }
  std::vector<double> a;
  if (!ok || !io::ParseFiniteNumbers(items, &a).empty()) {
    YAML::Emitter em;
    em << YAML::Flow << e;
    g.Fail("cases", "expected element " + std::to_string(i) +
                        " to be [phi_xf, phi_yf, phi_z] in degrees, got " + em.c_str());
  }
  const control::PaperCase c{a[0], a[1], a[2]};
  if (const std::string p = control::PaperCaseProblem(c); !p.empty()) {
    g.Fail("cases", "element " + std::to_string(i) + ": " + p);
  }
  return c;
}

// grid.cases: distinct paper cases; absent: none (the base's initial pose, which it must have).
std::vector<control::PaperCase> ParseCases(const io::YamlMap& g, const Study& s) {
  if (!g.Has("cases")) {
    g.GetDouble("cases", 0.0);  // marks the key as read
    if (!s.base.paper_case && !s.base.initial_pose) {
      g.Fail("cases", "missing: the base scenario " + s.base_path + " has no initial pose");
    }
    return {};
  }
  const YAML::Node n = g.GetNode("cases");
  if (!n.IsSequence() || n.size() == 0) {
    g.Fail("cases", "expected a non-empty list of [phi_xf, phi_yf, phi_z] (deg)");
  }
  std::vector<control::PaperCase> cases;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const control::PaperCase c = ParseCase(g, n[i], i);
    for (const control::PaperCase& o : cases) {
      if (o.phi_xf_deg == c.phi_xf_deg && o.phi_yf_deg == c.phi_yf_deg &&
          o.phi_z_deg == c.phi_z_deg) {
        g.Fail("cases", "duplicate case " + CaseText(c));
      }
    }
    cases.push_back(c);
  }
  return cases;
}

// grid.modes (control::ParseModes); absent: the base's modes.
std::vector<control::Modulation> ParseGridModes(const io::YamlMap& g, const ScenarioFile& base) {
  if (!g.Has("modes")) {
    g.GetString("modes", "");  // marks the key as read
    return base.options.modes;
  }
  std::vector<control::Modulation> modes;
  const std::string problem = control::ParseModes(g.GetStrings("modes"), &modes);
  if (!problem.empty()) g.Fail("modes", problem);
  return modes;
}

// grid.seeds: a list or {first, count}; absent: the base's seed.
std::vector<std::uint64_t> ParseSeeds(const io::YamlMap& g, std::uint64_t fallback) {
  if (!g.Has("seeds")) {
    g.GetDouble("seeds", 0.0);  // marks the key as read
    return {fallback};
  }
  std::vector<std::uint64_t> seeds;
  if (!g.GetNode("seeds").IsMap()) {
    for (double x : NumberAxis(g, "seeds", 0.0)) seeds.push_back(ToSeed(g, "seeds", x));
    return seeds;
  }
  const io::YamlMap sm = g.GetMap("seeds");
  const int first = sm.GetInt("first");
  const int count = sm.GetInt("count");
  sm.CheckNoUnknownKeys();
  if (first < 0) sm.Fail("first", "expected a non-negative seed, got " + std::to_string(first));
  if (count < 1 || count > 1000000) {
    sm.Fail("count", "expected 1 to 1000000 seeds, got " + std::to_string(count));
  }
  if (static_cast<long long>(first) + count - 1 > 2147483647LL) {
    sm.Fail("count", "seeds beyond 2147483647");
  }
  for (int k = 0; k < count; ++k) seeds.push_back(static_cast<std::uint64_t>(first) + k);
  return seeds;
}

// A grid key that needs the base's vision section.
void NeedsVision(const io::YamlMap& g, const char* key, const Study& s) {
  if (!g.Has(key)) return;
  g.Fail(key, "the base scenario " + s.base_path +
                  " has no vision section (image noise, blur, drops and seeds need one)");
}

// The grid: its axes, each a list of distinct values (absent: the base's value). The vision
// values are checked per grid point (CheckGridPoints).
void ParseGrid(const io::YamlMap& g, Study* s) {
  s->cases = ParseCases(g, *s);
  s->modes = ParseGridModes(g, s->base);
  const bool vision = s->base.vision.has_value();
  if (!vision) {
    for (const GridAxis& axis : kGridAxes) {
      if (axis.needs_vision) NeedsVision(g, axis.key, *s);
    }
    NeedsVision(g, "seeds", *s);
  }
  // The base with a vision section (the defaults where it has none): every axis's setting.
  ScenarioFile probe = s->base;
  if (!probe.vision) probe.vision.emplace();
  for (std::size_t k = 0; k < kNumGridAxes; ++k) {
    const GridAxis& axis = kGridAxes[k];
    const std::optional<double> base_value = settings::GetNumber(probe, axis.scenario_key);
    PULSEVS_CHECK(base_value.has_value());  // kGridAxes names numeric scenario keys (tested)
    s->axes[k] = NumberAxis(g, axis.key, *base_value);
    for (double x : s->axes[k]) {
      if (const std::string p = settings::SetNumber(&probe, axis.scenario_key, x); !p.empty()) {
        g.Fail(axis.key, p);
      }
    }
  }
  s->seeds = ParseSeeds(g, probe.vision->loop.seed);
  g.CheckNoUnknownKeys();
}

// max_time_s: optional, in (0, 1e5] s.
std::optional<double> ParseMaxTime(const io::YamlMap& root) {
  if (!root.Has("max_time_s")) {
    root.GetDouble("max_time_s", 0.0);  // marks the key as read
    return std::nullopt;
  }
  const double t = root.GetDouble("max_time_s");
  if (!(t > 0.0 && t <= 1e5)) {
    root.Fail("max_time_s", io::Expected("a duration in (0, 1e5] s", t));
  }
  return t;
}

// The study key of a vision setting that the grid varies (ScenarioFor); empty for the others.
std::string GridKeyOf(const std::string& vision_key) {
  if (vision_key == "seed") return "seeds";
  for (const GridAxis& axis : kGridAxes) {
    if ("vision." + vision_key == axis.scenario_key) return axis.key;
  }
  return "";
}

// Every grid point's scenario, checked as a run checks it (nothing is created on bad input):
// the experiment's options and the vision settings (ValidateVision), a vision problem named
// by its grid key.
void CheckGridPoints(const Study& s, const io::YamlMap& g, const std::vector<GridPoint>& grid) {
  for (const GridPoint& p : grid) {
    const ScenarioFile sc = ScenarioFor(s, p);
    const std::string problem = sc.options.Validate();
    if (!problem.empty()) {
      throw InputError(s.path + ": grid point " + GridLine(p) + ": " + problem);
    }
    std::string key;
    const std::string vision = sc.vision ? ValidateVision(*sc.vision, &key) : "";
    if (vision.empty()) continue;
    const std::string grid_key = GridKeyOf(key);
    if (!grid_key.empty()) g.Fail(grid_key, vision);
    throw InputError(s.base_path + ": vision." + key + ": " + vision);
  }
}

// The grid's size against kMaxGridPoints, before the grid is built.
void CheckGridSize(const Study& s) {
  const std::size_t n = GridSize(s);
  if (n <= kMaxGridPoints) return;
  std::string sizes = std::to_string(std::max<std::size_t>(1, s.cases.size()));
  std::string names = "cases";
  for (std::size_t k = 0; k < kNumGridAxes; ++k) {
    sizes += " x " + std::to_string(s.axes[k].size());
    names += std::string(" x ") + kGridAxes[k].key;
  }
  sizes += " x " + std::to_string(s.seeds.size());
  throw InputError(s.path + ": grid: " + sizes + " (" + names + " x seeds) is more than " +
                   std::to_string(kMaxGridPoints) + " runs, the most a study may hold");
}

// `path` hashed as one of the study's inputs.
// `bytes`: the file's contents where they were already read (hashed as checked).
void AddInput(Study* s, const std::string& role, const std::string& path,
              const std::string* bytes = nullptr) {
  s->inputs.push_back({role, path, Fnv1a(bytes ? *bytes : io::ReadRegularFile(path))});
}

// An InputError about the base scenario's vision.<key>, naming the study and the base.
[[noreturn]] void FailVision(const Study& s, const std::string& key, const std::string& what) {
  throw InputError(s.path + ": base: " + s.base_path + ": vision." + key + ": " + what);
}

// The target and camera that every run loads, checked as the runs would (the renderer's
// refusal of a lens or an exposure on a textured print, the occluded feature, the texture decoded
// once), and hashed.
void CheckVisionAssets(Study* s) {
  const VisionSection& v = *s->base.vision;
  io::TargetAsset ta;
  PinholeCamera cam;
  const std::string camera_path = ResolveCameraPath(v.camera);
  try {
    ta = io::LoadTarget(v.target);
    // A truncated or corrupt texture fails now, not in a run.
    io::DecodePngGray(ta.texture_png, ta.texture_path);
  } catch (const InputError& e) {
    FailVision(*s, "target", e.what());
  }
  try {
    cam = io::LoadCamera(camera_path);
  } catch (const InputError& e) {
    FailVision(*s, "camera", e.what());
  }
  if (ta.print != io::TargetPrint::kDiscs &&
      (cam.HasDistortion() || v.loop.formation.Timed(cam.height))) {
    FailVision(*s, "camera",
               camera_path +
                   ": a lens, an exposure over time or a rolling shutter is rendered for the "
                   "analytic disc print only, and target '" +
                   ta.target.name + "' is a texture");
  }
  const int nfeat = static_cast<int>(ta.target.features.size());
  if (v.loop.occlude_feature >= nfeat) {
    FailVision(*s, "occlude.feature",
               "expected a feature index of target '" + ta.target.name + "' (0 to " +
                   std::to_string(nfeat - 1) + "), got " + std::to_string(v.loop.occlude_feature));
  }
  AddInput(s, "target", ta.yaml_path);
  AddInput(s, "mesh", ta.mesh_path, &ta.mesh_obj);
  AddInput(s, "texture", ta.texture_path, &ta.texture_png);
  AddInput(s, "camera", camera_path);
}

// Identifies the study, the contents of every file it reads, its overrides and the program's
// columns, for --resume.
std::string Fingerprint(const Study& s, const std::vector<GridPoint>& grid) {
  std::string key = SweepCsvHeader();
  for (const StudyInput& in : s.inputs) {
    key += in.role;
    key += '\0';
    key += in.fnv1a;
    key += '\0';
  }
  for (const auto& [k, v] : s.overrides) {  // (none: the fingerprint of earlier versions)
    for (const std::string* part : {&k, &v}) {
      key += *part;
      key += '\0';
    }
  }
  for (const GridPoint& p : grid) {
    key += GridLine(p);
    key += '\n';
  }
  return Fnv1a(key);
}

}  // namespace

std::string RunId(int index) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%06d", index);
  return buf;
}

Study LoadStudy(const std::string& path,
                const std::vector<std::pair<std::string, std::string>>& overrides) {
  const io::YamlMap root = io::YamlMap::LoadFile(path, overrides);
  Study s;
  s.path = path;
  s.overrides = overrides;
  LoadBase(root, &s);
  const io::YamlMap g = root.GetMap("grid");
  ParseGrid(g, &s);
  s.max_time_s = ParseMaxTime(root);
  root.CheckNoUnknownKeys();
  CheckGridSize(s);  // before the grid is built
  // Everything a run loads, checked now (nothing is created on bad input).
  AddInput(&s, "study", s.path);
  AddInput(&s, "base", s.base_path);
  if (s.base.vision) CheckVisionAssets(&s);
  if (s.base.robot) AddInput(&s, "robot", s.base.robot->model_path);
  const std::vector<GridPoint> grid = EnumerateGrid(s);
  CheckGridPoints(s, g, grid);
  s.fingerprint = Fingerprint(s, grid);
  return s;
}

std::size_t GridSize(const Study& s) {
  std::vector<std::size_t> sizes = {std::max<std::size_t>(1, s.cases.size()), s.seeds.size()};
  for (const std::vector<double>& axis : s.axes) sizes.push_back(axis.size());
  std::size_t n = 1;
  for (std::size_t k : sizes) {
    if (k == 0) return 0;
    if (k > kMaxGridPoints / n) return kMaxGridPoints + 1;  // n * k > kMaxGridPoints
    n *= k;
  }
  return n;
}

namespace {

// Advances the odometer `at` over the axes (the last fastest); false once it has wrapped.
bool NextIndex(const std::array<std::vector<double>, kNumGridAxes>& axes,
               std::array<std::size_t, kNumGridAxes>* at) {
  for (std::size_t k = kNumGridAxes; k-- > 0;) {
    if (++(*at)[k] < axes[k].size()) return true;
    (*at)[k] = 0;
  }
  return false;
}

}  // namespace

std::vector<GridPoint> EnumerateGrid(const Study& s) {
  CheckGridSize(s);
  std::vector<std::optional<control::PaperCase>> cases;
  if (s.cases.empty()) {
    cases.push_back(s.base.paper_case);  // nullopt: the base's explicit pose
  } else {
    for (const control::PaperCase& c : s.cases) cases.emplace_back(c);
  }
  std::vector<GridPoint> out;
  for (const auto& c : cases) {
    // An odometer over the axes, the last fastest (then the seeds, innermost).
    std::array<std::size_t, kNumGridAxes> at{};
    do {
      for (std::uint64_t seed : s.seeds) {
        GridPoint p;
        p.index = static_cast<int>(out.size());
        p.paper_case = c;
        for (std::size_t k = 0; k < kNumGridAxes; ++k) p.values[k] = s.axes[k][at[k]];
        p.seed = seed;
        out.push_back(p);
      }
    } while (NextIndex(s.axes, &at));
  }
  return out;
}

ScenarioFile ScenarioFor(const Study& s, const GridPoint& p) {
  ScenarioFile sc = s.base;
  if (p.paper_case) {
    sc.paper_case = p.paper_case;
    sc.initial_pose.reset();
  }
  sc.options.modes = s.modes;
  if (s.max_time_s) sc.options.max_time_s = *s.max_time_s;
  for (std::size_t k = 0; k < kNumGridAxes; ++k) {
    // Checked when the study was loaded; a vision axis of a base without vision sets nothing.
    settings::SetNumber(&sc, kGridAxes[k].scenario_key, p.values[k]);
  }
  if (sc.vision) {
    sc.vision->loop.seed = p.seed;
    sc.vision->loop.dump_images_every = 0;
  }
  return sc;
}

}  // namespace pulsevs::studies
