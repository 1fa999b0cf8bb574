#include "studies/sweep.h"

#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "control/pbvs.h"
#include "core/error.h"
#include "io/camera_io.h"
#include "io/file.h"
#include "io/png_io.h"
#include "io/target_io.h"
#include "io/text.h"
#include "io/yaml_util.h"
#include "renderer/renderer.h"
#include "sim/run_scenario.h"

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

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot read file");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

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
  s += io::Num(c.phi_xf_deg);
  s += ", ";
  s += io::Num(c.phi_yf_deg);
  s += ", ";
  s += io::Num(c.phi_z_deg);
  s += "]";
  return s;
}

// The grid point's fields: the case (3 fields, empty for an explicit pose) and the rest.
std::string CaseFields(const GridPoint& p) {
  if (!p.paper_case) return ",,";
  std::string s = io::Num(p.paper_case->phi_xf_deg);
  s += ',';
  s += io::Num(p.paper_case->phi_yf_deg);
  s += ',';
  s += io::Num(p.paper_case->phi_z_deg);
  return s;
}
std::string ImageFields(const GridPoint& p) {
  std::string s = io::Num(p.noise_sigma);
  s += ',';
  s += io::Num(p.blur_sigma_px);
  s += ',';
  s += std::to_string(p.latency_frames);
  s += ',';
  s += io::Num(p.drop_probability);
  s += ',';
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

// The CSV rows of one finished run (one per mode, in the study's mode order).
std::string RowsFor(const GridPoint& p, const RunOutcome& r) {
  std::string out;
  const bool est = r.experiment.has_estimates;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const control::ModeRun& m : r.experiment.runs) {
    std::string row = RunId(p.index);
    auto add = [&row](const std::string& v) {
      row += ',';
      row += v;
    };
    add(CaseFields(p));
    add(NameOf(m.mode));
    add(ImageFields(p));
    add(NameOf(m.result.status));
    add(std::to_string(m.result.ticks));
    add(std::to_string(m.result.frames));
    add(std::to_string(m.result.frames_invalid));
    add(io::CsvField(m.ripple_table.epsilon));
    add(io::CsvField(m.ripple_table.delta));
    add(io::CsvField(est ? m.ripple_table_estimated.epsilon : nan));
    add(io::CsvField(est ? m.ripple_table_estimated.delta : nan));
    add(io::CsvField(est ? m.ripple_table_vs_ideal.epsilon : nan));
    add(io::CsvField(est ? m.ripple_table_vs_ideal.delta : nan));
    const control::ErrorNorms e = control::ErrorNormsOf(m.result.X_CsC_final);
    add(io::CsvField(e.translation_m));
    add(io::CsvField(e.rotation_rad));
    add(io::CsvField(m.result.convergence_time_s >= 0 ? m.result.convergence_time_s : nan));
    add(std::to_string(m.result.first_turn));
    row += '\n';
    out += row;
  }
  return out;
}

double Seconds(const timeval& t) {
  return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
}

// The workers' shared state: the next run to take, counts, the first failure and each
// run's timing. In anonymous memory shared with the worker processes (MAP_SHARED) when
// there are several; the atomics are lock-free, so they are atomic across processes too.
struct WorkQueue {
  struct Timing {
    double wall_s = 0.0, cpu_s = 0.0;  // cpu: the worker thread's
    int ran = 0;
  };
  enum : int { kNone = 0, kInputError = 1, kOtherError = 2 };
  static_assert(std::atomic<std::size_t>::is_always_lock_free &&
                std::atomic<int>::is_always_lock_free);

  std::atomic<std::size_t> next{0};
  std::atomic<int> done{0};
  std::atomic<int> failed{kNone};  // the kind of the first failure
  std::size_t bytes = 0;
  char message[4096] = {};  // its message; read once every worker has ended

  static WorkQueue* Create(std::size_t runs, bool shared) {
    const std::size_t bytes = sizeof(WorkQueue) + runs * sizeof(Timing);
    void* m = ::mmap(nullptr, bytes, PROT_READ | PROT_WRITE,
                     (shared ? MAP_SHARED : MAP_PRIVATE) | MAP_ANONYMOUS, -1, 0);
    if (m == MAP_FAILED) throw std::runtime_error("sweep: mmap of the work queue failed");
    WorkQueue* q = new (m) WorkQueue;
    q->bytes = bytes;
    for (std::size_t i = 0; i < runs; ++i) new (q->timing() + i) Timing;
    return q;
  }
  static void Destroy(WorkQueue* q) {
    const std::size_t bytes = q->bytes;
    q->~WorkQueue();
    ::munmap(q, bytes);
  }
  Timing* timing() { return reinterpret_cast<Timing*>(this + 1); }
  void Fail(int kind, const std::string& what) {
    int none = kNone;
    if (!failed.compare_exchange_strong(none, kind)) return;  // the first one is reported
    std::snprintf(message, sizeof message, "%s", what.c_str());
  }
};
static_assert(sizeof(WorkQueue) % alignof(WorkQueue::Timing) == 0);

double ProcessCpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return Seconds(u.ru_utime) + Seconds(u.ru_stime);
}

double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

std::string ManifestText(const Study& s, const std::vector<GridPoint>& grid) {
  nlohmann::ordered_json j;
  j["pulsevs_sweep"] = 1;
  j["study"] = fs::absolute(s.path).lexically_normal().string();
  j["base"] = fs::absolute(s.base_path).lexically_normal().string();
  j["fingerprint"] = s.fingerprint;
  nlohmann::ordered_json inputs = nlohmann::ordered_json::array();
  for (const StudyInput& in : s.inputs) {
    inputs.push_back({{"role", in.role},
                      {"path", fs::absolute(in.path).lexically_normal().string()},
                      {"fnv1a", in.fnv1a}});
  }
  j["inputs"] = inputs;
  j["grid_points"] = grid.size();
  std::string modes;
  for (control::Modulation m : s.modes) {
    if (!modes.empty()) modes += ',';
    modes += NameOf(m);
  }
  j["modes"] = modes;
  j["columns"] = SweepCsvHeader().substr(0, SweepCsvHeader().size() - 1);
  return j.dump(2) + "\n";
}

bool IsTemporary(const fs::path& p) { return p.filename().string().starts_with("."); }

// Steps of LoadStudy.

// base: the scenario, relative to the study file, loaded (and so checked) now.
void LoadBase(const io::YamlMap& root, Study* s) {
  const std::string base_rel = root.GetString("base");
  fs::path bp(base_rel);
  if (bp.is_relative()) bp = fs::path(s->path).parent_path() / bp;
  s->base_path = bp.lexically_normal().string();
  std::error_code ec;  // (a name too long for the system is an error code, not an exception)
  if (!fs::is_regular_file(s->base_path, ec)) {
    root.Fail("base",
              "no such scenario file '" + base_rel + "' (resolved to " + s->base_path + ")");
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

// grid.latency_frames: whole numbers of frames in [0, 1000].
std::vector<int> LatencyAxis(const io::YamlMap& g, int fallback) {
  std::vector<int> out;
  for (double x : NumberAxis(g, "latency_frames", fallback)) {
    if (!IsWholeNumber(x) || x < 0 || x > 1000) {
      g.Fail("latency_frames", io::Expected("whole numbers of frames in [0, 1000]", x));
    }
    out.push_back(static_cast<int>(x));
  }
  return out;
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

// The grid: its axes, each a list of distinct values (absent: the base's value). The vision
// values are checked per grid point (CheckGridPoints).
void ParseGrid(const io::YamlMap& g, Study* s) {
  s->cases = ParseCases(g, *s);
  s->modes = ParseGridModes(g, s->base);
  const bool vision = s->base.vision.has_value();
  for (const char* key : {"noise_sigma", "blur_sigma_px", "drop_probability", "seeds"}) {
    if (!vision && g.Has(key)) {
      g.Fail(key, "the base scenario " + s->base_path +
                      " has no vision section (image noise, blur, drops and seeds need one)");
    }
  }
  const VisionLoopOptions vdef = vision ? s->base.vision->loop : VisionLoopOptions{};
  s->noise_sigma = NumberAxis(g, "noise_sigma", vdef.formation.noise_sigma);
  s->blur_sigma_px = NumberAxis(g, "blur_sigma_px", vdef.formation.blur_sigma_px);
  s->drop_probability = NumberAxis(g, "drop_probability", vdef.drop_probability);
  s->latency_frames = LatencyAxis(g, s->base.options.latency_frames);
  s->seeds = ParseSeeds(g, vdef.seed);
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
  for (const char* k : {"noise_sigma", "blur_sigma_px", "drop_probability"}) {
    if (vision_key == k) return k;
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
  std::string axes = std::to_string(std::max<std::size_t>(1, s.cases.size()));
  for (std::size_t k : {s.noise_sigma.size(), s.blur_sigma_px.size(), s.latency_frames.size(),
                        s.drop_probability.size(), s.seeds.size()}) {
    axes += " x ";
    axes += std::to_string(k);
  }
  throw InputError(s.path + ": grid: " + axes +
                   " (cases x noise_sigma x blur_sigma_px x latency_frames x "
                   "drop_probability x seeds) is more than " +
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
// refusal of lens distortion, the occluded feature, the texture decoded once), and hashed.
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
  if (cam.HasDistortion()) {
    FailVision(*s, "camera",
               camera_path +
                   ": lens distortion (distortion_coefficients not all zero) is not rendered; "
                   "use an undistorted camera (all coefficients 0 or distortion_model none)");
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

// Identifies the study, the contents of every file it reads and the program's columns, for
// --resume.
std::string Fingerprint(const Study& s, const std::vector<GridPoint>& grid) {
  std::string key = SweepCsvHeader();
  for (const StudyInput& in : s.inputs) {
    key += in.role;
    key += '\0';
    key += in.fnv1a;
    key += '\0';
  }
  for (const GridPoint& p : grid) {
    key += GridLine(p);
    key += '\n';
  }
  return Fnv1a(key);
}

// Steps of RunSweep.

// Which input of the study differs from what the old sweep.json recorded ("the camera file
// X changed since"), or "" if none can be named.
std::string ChangedInput(const Study& s, const nlohmann::json& old) {
  if (!old.contains("inputs") || !old["inputs"].is_array()) return "";
  for (const StudyInput& in : s.inputs) {
    bool found = false;
    for (const nlohmann::json& e : old["inputs"]) {
      if (!e.is_object() || e.value("role", "") != in.role) continue;
      found = true;
      if (e.value("fnv1a", "") != in.fnv1a) {
        return "the " + in.role + " file " + in.path + " changed since (its contents differ)";
      }
    }
    if (!found) return "the " + in.role + " file " + in.path + " is new to this study";
  }
  return "";
}

// --out: a name, and if it exists a directory of ours that we may write in, whose parts/
// (if any) is a directory itself, not a link out of it.
void CheckOutDir(const std::string& out) {
  if (!io::CheckOutputDir("sweep", out)) return;  // to be created
  struct stat st {};
  if (::stat(out.c_str(), &st) != 0) {
    throw InputError("sweep: --out " + out + ": " + std::strerror(errno));
  }
  if (st.st_uid != ::geteuid() || ::access(out.c_str(), W_OK | X_OK) != 0) {
    throw InputError("sweep: --out " + out +
                     ": a directory that is not this user's own or not writable");
  }
  const std::string parts = (fs::path(out) / "parts").string();
  if (::lstat(parts.c_str(), &st) == 0 && !S_ISDIR(st.st_mode)) {
    throw InputError("sweep: --out " + out + ": parts exists and is not a directory");
  }
}

// A non-empty DIR may only be continued (--resume) and only if it holds this sweep.
void CheckResumable(const Study& s, const SweepOptions& o) {
  const fs::path dir(o.out_dir);
  if (!o.resume) {
    throw InputError("sweep: --out " + o.out_dir +
                     ": directory is not empty; give --resume to continue the sweep there, "
                     "or an empty or new directory");
  }
  const fs::path mf = dir / "sweep.json";
  if (!fs::is_regular_file(mf)) {
    throw InputError("sweep: --resume: " + o.out_dir +
                     " is not empty and has no sweep.json (not a sweep directory)");
  }
  nlohmann::json old;
  try {
    old = nlohmann::json::parse(io::ReadRegularFile(mf.string()));
  } catch (const nlohmann::json::exception&) {
    throw InputError("sweep: --resume: " + mf.string() + ": unreadable");
  }
  if (!old.contains("fingerprint") || old["fingerprint"] != s.fingerprint) {
    const std::string changed = ChangedInput(s, old);
    throw InputError("sweep: --resume: " + o.out_dir + " holds a different sweep (" +
                     (changed.empty() ? std::string("the study, a file it reads or the "
                                                    "program's columns changed since")
                                      : changed) +
                     ": fingerprint " +
                     (old.contains("fingerprint") ? old["fingerprint"].dump() : "none") +
                     ", now \"" + s.fingerprint + "\")");
  }
}

// DIR new or empty (sweep.json is written) or a sweep to resume; DIR/parts without the
// leftovers of runs killed while writing.
void PrepareOutDir(const Study& s, const SweepOptions& o, const std::vector<GridPoint>& grid) {
  const fs::path dir(o.out_dir);
  CheckOutDir(o.out_dir);
  std::error_code ec;
  const bool exists = fs::exists(dir, ec);
  const bool empty = !exists || fs::is_empty(dir, ec);
  if (!empty) CheckResumable(s, o);
  const std::string manifest = ManifestText(s, grid);
  fs::create_directories(dir / "parts", ec);
  if (ec) {
    throw InputError("sweep: --out " + o.out_dir + ": cannot create the directory (" +
                     ec.message() + ")");
  }
  if (empty) io::WriteFileAtomic((dir / "sweep.json").string(), manifest);
  for (const auto& e : fs::directory_iterator(dir / "parts")) {
    if (IsTemporary(e.path())) fs::remove(e.path(), ec);
  }
}

// A run's part, DIR/parts/<id>.csv, and the FNV-1a hash of its bytes, DIR/parts/<id>.fnv1a
// (written after the part: a run killed in between has no hash and is run again).
fs::path PartPath(const fs::path& parts, int index) { return parts / (RunId(index) + ".csv"); }
fs::path HashPath(const fs::path& parts, int index) { return parts / (RunId(index) + ".fnv1a"); }

// CSV fields of a part: a status word, a count, a finite number or nothing.
bool IsWord(const std::string& f) {
  return !f.empty() && f.find_first_not_of("abcdefghijklmnopqrstuvwxyz_-") == std::string::npos;
}
bool IsCount(const std::string& f) {
  return !f.empty() && f.size() < 19 && f.find_first_not_of("0123456789") == std::string::npos;
}
bool IsFiniteOrEmpty(const std::string& f) {
  if (f.empty()) return true;
  if (f.size() > 40 || f.find_first_not_of("0123456789+-.e") != std::string::npos) return false;
  char* end = nullptr;
  const double v = std::strtod(f.c_str(), &end);
  return *end == '\0' && std::isfinite(v);
}

// What is wrong with the rows `text` of grid point p, or "": one row per mode of the study,
// each with the header's number of fields, the grid point's own columns, a status word,
// counts and finite numbers (or empty fields).
std::string RowsProblem(const Study& s, const GridPoint& p, const std::string& text) {
  if (text.empty()) return "empty";
  if (text.back() != '\n') return "truncated (no final newline)";
  std::vector<std::string> lines;
  for (std::size_t a = 0, b; a < text.size(); a = b + 1) {
    b = text.find('\n', a);
    lines.push_back(text.substr(a, b - a));
  }
  if (lines.size() != s.modes.size()) {
    return std::to_string(lines.size()) + " rows, expected " + std::to_string(s.modes.size());
  }
  const std::string header = SweepCsvHeader();
  const std::size_t ncols =
      static_cast<std::size_t>(std::count(header.begin(), header.end(), ',')) + 1;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string where = "row " + std::to_string(i + 1) + ": ";
    std::vector<std::string> f;
    std::stringstream ss(lines[i] + ",");
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    if (f.size() != ncols) {
      return where + std::to_string(f.size()) + " fields, expected " + std::to_string(ncols);
    }
    std::string prefix = RunId(p.index) + ",";
    prefix += CaseFields(p) + ",";
    prefix += NameOf(s.modes[i]);
    prefix += "," + ImageFields(p) + ",";
    if (!lines[i].starts_with(prefix)) return where + "not grid point " + GridLine(p);
    bool ok = IsWord(f[10]);
    for (std::size_t k = 11; ok && k < ncols; ++k) {
      ok = k < 14 ? IsCount(f[k]) : IsFiniteOrEmpty(f[k]);
    }
    if (!ok) return where + "a field that is not a count or a finite number";
  }
  return "";
}

// What is wrong with the part of grid point p on disk, or "" (see RowsProblem): its hash
// must be that of its bytes.
std::string PartProblem(const Study& s, const fs::path& parts, const GridPoint& p,
                        std::string* text) {
  std::string hash;
  try {
    *text = io::ReadRegularFile(PartPath(parts, p.index).string());
    hash = io::ReadRegularFile(HashPath(parts, p.index).string(), 64);
  } catch (const InputError& e) {
    return e.what();
  }
  if (hash != Fnv1a(*text) + "\n") {
    return "its bytes do not match the hash recorded when it was written";
  }
  return RowsProblem(s, p, *text);
}

// What this process's workers run: the shard's grid points without a part on disk.
struct Runs {
  const Study* study = nullptr;
  fs::path parts;
  std::vector<const GridPoint*> mine, todo;  // the shard's points; those still to run
  int skipped = 0;                           // finished before
  bool progress = false;
};

Runs SelectRuns(const Study& s, const std::vector<GridPoint>& grid, const SweepOptions& o) {
  Runs r;
  r.study = &s;
  r.parts = fs::path(o.out_dir) / "parts";
  r.progress = o.progress;
  for (const GridPoint& p : grid) {
    if (p.index % o.shard_n != o.shard_k - 1) continue;
    r.mine.push_back(&p);
    const fs::path part = PartPath(r.parts, p.index);
    std::error_code ec;
    if (!fs::exists(fs::symlink_status(part, ec))) {
      r.todo.push_back(&p);
      continue;
    }
    std::string text;
    const std::string problem = PartProblem(s, r.parts, p, &text);
    if (problem.empty()) {
      ++r.skipped;
      continue;
    }
    std::fprintf(stderr, "sweep: --resume: %s: %s; running it again\n", part.c_str(),
                 problem.c_str());
    fs::remove(part, ec);
    fs::remove(HashPath(r.parts, p.index), ec);
    r.todo.push_back(&p);
  }
  return r;
}

// One worker: takes runs from the queue until none is left or a worker failed; writes each
// run's part and timing. A failure is recorded in the queue, never thrown.
void WorkOff(const Runs& runs, WorkQueue* q) {
  VisionLoopCache loops;  // this worker's EGL context and texture, reused between runs
  const int total = static_cast<int>(runs.todo.size());
  try {
    for (;;) {
      if (q->failed.load() != 0) return;
      const std::size_t i = q->next.fetch_add(1);
      if (i >= runs.todo.size()) return;
      const GridPoint& p = *runs.todo[i];
      const auto w0 = std::chrono::steady_clock::now();
      const double c0 = ThreadCpuSeconds();
      RunRequest req;
      req.scenario = ScenarioFor(*runs.study, p);
      req.traces = false;
      req.loops = &loops;
      const RunOutcome r = RunScenario(req);
      const std::string rows = RowsFor(p, r);
      io::WriteFileAtomic(PartPath(runs.parts, p.index).string(), rows);
      io::WriteFileAtomic(HashPath(runs.parts, p.index).string(), Fnv1a(rows) + "\n");
      WorkQueue::Timing& t = q->timing()[i];
      t.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
      t.cpu_s = ThreadCpuSeconds() - c0;
      t.ran = 1;
      const int n = q->done.fetch_add(1) + 1;
      if (runs.progress) {  // one write(2) each: lines of different workers do not mix
        char line[96];
        std::snprintf(line, sizeof line, "\rsweep: %d/%d runs (%d done before)%s", n, total,
                      runs.skipped, n == total ? "\n" : "");
        std::fputs(line, stderr);
      }
    }
  } catch (const InputError& e) {
    q->Fail(WorkQueue::kInputError, e.what());
  } catch (const std::exception& e) {
    q->Fail(WorkQueue::kOtherError, e.what());
  }
}

// CPU time and peak memory of the worker processes.
struct WorkerUsage {
  double cpu_s = 0.0;
  long peak_rss_kib = 0;
};

// Waits for worker `pid`; how it ended goes to the queue (a failure) and *usage.
void WaitWorker(pid_t pid, const fs::path& parts, WorkQueue* q, WorkerUsage* usage) {
  int status = 0;
  rusage u{};
  pid_t got;
  while ((got = ::wait4(pid, &status, 0, &u)) < 0 && errno == EINTR) {
  }
  if (got < 0) {
    q->Fail(WorkQueue::kOtherError, "sweep: waiting for worker process " + std::to_string(pid) +
                                        " failed: " + std::strerror(errno));
    return;
  }
  usage->cpu_s += Seconds(u.ru_utime) + Seconds(u.ru_stime);
  usage->peak_rss_kib = std::max(usage->peak_rss_kib, u.ru_maxrss);
  if (WIFSIGNALED(status)) {
    q->Fail(WorkQueue::kOtherError,
            "sweep: worker process " + std::to_string(pid) + " was killed by signal " +
                std::to_string(WTERMSIG(status)) + "; the finished runs are kept in " +
                parts.string() + ", --resume continues");
  } else if (WEXITSTATUS(status) != 0 && q->failed.load() == 0) {
    q->Fail(WorkQueue::kOtherError, "sweep: worker process " + std::to_string(pid) +
                                        " exited with status " +
                                        std::to_string(WEXITSTATUS(status)));
  }
}

// Runs `nworkers` forked worker processes (WorkOff) and waits for them all.
// Workers are processes, not threads: a driver may serialise the contexts of one process
// (llvmpipe rasterises all of a process's contexts through one queue, so two threads reached
// only 1.3x one), while processes share nothing but `q`.
WorkerUsage ForkWorkers(int nworkers, const Runs& runs, WorkQueue* q) {
  PULSEVS_CHECK(!renderer::AnyDisplayInitialized());  // fork() before any EGL state
  std::fflush(nullptr);
  // Workers must stay waitable: an inherited SIG_IGN for SIGCHLD would have the kernel
  // reap them, hiding how they ended.
  struct sigaction old_chld {};
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  ::sigemptyset(&dfl.sa_mask);
  ::sigaction(SIGCHLD, &dfl, &old_chld);
  const pid_t parent = ::getpid();
  std::vector<pid_t> pids;
  for (int k = 0; k < nworkers; ++k) {
    const pid_t pid = ::fork();
    if (pid < 0) {
      q->Fail(WorkQueue::kOtherError, std::string("sweep: fork failed: ") + std::strerror(errno));
      break;
    }
    if (pid == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGTERM);  // do not outlive a killed sweep
      if (::getppid() != parent) ::_exit(1);
      WorkOff(runs, q);
      std::fflush(nullptr);
      ::_exit(0);  // no atexit handlers or destructors of the parent's state
    }
    pids.push_back(pid);
  }
  WorkerUsage usage;
  for (const pid_t pid : pids) WaitWorker(pid, runs.parts, q, &usage);
  ::sigaction(SIGCHLD, &old_chld, nullptr);
  return usage;
}

// The first failure of a worker, thrown as the kind it was.
void ThrowIfFailed(const WorkQueue& q) {
  const int failure = q.failed.load();
  if (failure == 0) return;
  // (Empty if the failing worker died between claiming the failure and writing it.)
  const std::string message =
      q.message[0] != '\0' ? std::string(q.message) : "sweep: a worker failed without a message";
  if (failure == WorkQueue::kInputError) throw InputError(message);
  throw std::runtime_error(message);
}

// DIR/results.csv: the shard's rows in run id order, from the parts on disk. Returns the
// number of rows.
int CollectParts(const Runs& runs, const fs::path& dir) {
  std::string csv = SweepCsvHeader();
  int rows = 0;
  for (const GridPoint* p : runs.mine) {
    std::string part;
    const std::string problem = PartProblem(*runs.study, runs.parts, *p, &part);
    if (!problem.empty()) {
      throw std::runtime_error("sweep: " + PartPath(runs.parts, p->index).string() + ": " +
                               problem + " (changed while the sweep ran?)");
    }
    for (char c : part) rows += c == '\n' ? 1 : 0;
    csv += part;
  }
  io::WriteFileAtomic((dir / "results.csv").string(), csv);
  return rows;
}

// DIR/timing.csv: wall and CPU seconds of each run made now, in run id order.
void WriteTiming(const Runs& runs, WorkQueue* q, const fs::path& dir) {
  std::map<int, WorkQueue::Timing> timings;
  for (std::size_t i = 0; i < runs.todo.size(); ++i) {
    if (q->timing()[i].ran) timings[runs.todo[i]->index] = q->timing()[i];
  }
  std::string tcsv = "run_id,wall_s,thread_cpu_s\n";
  for (const auto& [index, t] : timings) {
    tcsv += RunId(index);
    tcsv += ',';
    tcsv += io::Num(t.wall_s);
    tcsv += ',';
    tcsv += io::Num(t.cpu_s);
    tcsv += '\n';
  }
  io::WriteFileAtomic((dir / "timing.csv").string(), tcsv);
}

}  // namespace

std::string SweepOptions::Validate() const {
  if (out_dir.empty()) return "sweep: --out: expected a directory name, got ''";
  if (jobs < 1 || jobs > 256) {
    return "sweep: --jobs: expected 1 to 256 workers, got " + std::to_string(jobs);
  }
  if (shard_n < 1 || shard_k < 1 || shard_k > shard_n) {
    return "sweep: --shard: expected K/N with 1 <= K <= N, got " + std::to_string(shard_k) + "/" +
           std::to_string(shard_n);
  }
  return "";
}

std::string RunId(int index) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%06d", index);
  return buf;
}

std::string SweepCsvHeader() {
  return "run_id,phi_xf_deg,phi_yf_deg,phi_z_deg,mode,noise_sigma,blur_sigma_px,latency_frames,"
         "drop_probability,seed,status,n_ticks,frames,frames_invalid,epsilon_table,delta_table,"
         "epsilon_table_estimated,delta_table_estimated,epsilon_table_vs_ideal,"
         "delta_table_vs_ideal,final_translation_error_m,final_rotation_error_rad,"
         "convergence_time_s,first_turn\n";
}

Study LoadStudy(const std::string& path) {
  const io::YamlMap root = io::YamlMap::LoadFile(path);
  Study s;
  s.path = path;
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
  std::size_t n = 1;
  for (std::size_t k :
       {std::max<std::size_t>(1, s.cases.size()), s.noise_sigma.size(), s.blur_sigma_px.size(),
        s.latency_frames.size(), s.drop_probability.size(), s.seeds.size()}) {
    if (k == 0) return 0;
    if (k > kMaxGridPoints / n) return kMaxGridPoints + 1;  // n * k > kMaxGridPoints
    n *= k;
  }
  return n;
}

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
    for (double noise : s.noise_sigma) {
      for (double blur : s.blur_sigma_px) {
        for (int lat : s.latency_frames) {
          for (double drop : s.drop_probability) {
            for (std::uint64_t seed : s.seeds) {
              GridPoint p;
              p.index = static_cast<int>(out.size());
              p.paper_case = c;
              p.noise_sigma = noise;
              p.blur_sigma_px = blur;
              p.latency_frames = lat;
              p.drop_probability = drop;
              p.seed = seed;
              out.push_back(p);
            }
          }
        }
      }
    }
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
  sc.options.latency_frames = p.latency_frames;
  if (s.max_time_s) sc.options.max_time_s = *s.max_time_s;
  if (sc.vision) {
    VisionLoopOptions& v = sc.vision->loop;
    v.formation.noise_sigma = p.noise_sigma;
    v.formation.blur_sigma_px = p.blur_sigma_px;
    v.drop_probability = p.drop_probability;
    v.seed = p.seed;
    v.dump_images_every = 0;
  }
  return sc;
}

SweepReport RunSweep(const Study& s, const SweepOptions& o) {
  const std::string problem = o.Validate();
  if (!problem.empty()) throw InputError(problem);
  const std::vector<GridPoint> grid = EnumerateGrid(s);
  PrepareOutDir(s, o, grid);
  const Runs runs = SelectRuns(s, grid, o);
  SweepReport rep;
  rep.grid_points = static_cast<int>(grid.size());
  rep.shard_points = static_cast<int>(runs.mine.size());
  rep.skipped = runs.skipped;
  const int nworkers = std::min<int>(o.jobs, std::max<int>(1, runs.todo.size()));
  // A worker is one core: its llvmpipe context rasterises on the worker's own thread
  // instead of spawning a rasteriser thread per core of the machine (which, in N workers
  // on an N-core node, oversubscribes the cores). Mesa reads LP_NUM_THREADS when the
  // display is initialised, in the worker. The user's setting wins; the images do not
  // depend on it (tests/sweep_test.cc compares a sweep run with LP_NUM_THREADS=2).
  ::setenv("LP_NUM_THREADS", "0", /*overwrite=*/0);
  const std::unique_ptr<WorkQueue, void (*)(WorkQueue*)> q(
      WorkQueue::Create(runs.todo.size(), /*shared=*/nworkers > 1), &WorkQueue::Destroy);
  const double cpu0 = ProcessCpuSeconds();
  const auto t0 = std::chrono::steady_clock::now();
  WorkerUsage workers;
  if (nworkers == 1) {
    WorkOff(runs, q.get());
  } else {
    workers = ForkWorkers(nworkers, runs, q.get());
  }
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  rep.cpu_s = ProcessCpuSeconds() - cpu0 + workers.cpu_s;
  rep.ran = q->done.load();
  ThrowIfFailed(*q);
  rep.rows = CollectParts(runs, o.out_dir);
  WriteTiming(runs, q.get(), o.out_dir);
  rep.cpu_s_per_run = rep.ran > 0 ? rep.cpu_s / rep.ran : 0.0;
  rep.runs_per_minute = rep.wall_s > 0 ? 60.0 * rep.ran / rep.wall_s : 0.0;
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  rep.peak_rss_kib = std::max(workers.peak_rss_kib, u.ru_maxrss);
  rep.workers = nworkers;
  return rep;
}

int MergeSweepCsv(const std::vector<std::string>& inputs, const std::string& out) {
  if (inputs.empty()) throw InputError("merge: no input CSV files");
  std::string header;
  // run id -> (input, its rows in order)
  std::map<long, std::pair<std::string, std::string>> runs;
  for (const std::string& in : inputs) {
    const std::string text = ReadText(in);
    std::istringstream ss(text);
    std::string line;
    if (!std::getline(ss, line)) throw InputError(in + ": empty file (expected a CSV header)");
    if (header.empty()) {
      header = line;
      if (header + "\n" != SweepCsvHeader()) {
        throw InputError(in + ": header is not that of pulsevs sweep results: '" + header + "'");
      }
    } else if (line != header) {
      throw InputError(in + ": header differs from " + inputs.front() + "'s: '" + line + "'");
    }
    std::map<long, std::string> here;
    int lineno = 1;
    while (std::getline(ss, line)) {
      ++lineno;
      if (line.empty()) continue;
      const std::string id = line.substr(0, line.find(','));
      char* end = nullptr;
      const long k = std::strtol(id.c_str(), &end, 10);
      if (id.empty() || *end != '\0' || k < 0) {
        throw InputError(in + ": line " + std::to_string(lineno) + ": bad run_id '" + id + "'");
      }
      here[k] += line;
      here[k] += '\n';
    }
    for (auto& [k, rows] : here) {
      const auto it = runs.find(k);
      if (it != runs.end()) {
        throw InputError(in + ": run_id " + RunId(static_cast<int>(k)) + " is also in " +
                         it->second.first + " (duplicate)");
      }
      runs[k] = {in, std::move(rows)};
    }
  }
  std::string csv = header + "\n";
  int rows = 0;
  for (const auto& [k, v] : runs) {
    csv += v.second;
    for (char c : v.second) rows += c == '\n' ? 1 : 0;
  }
  const fs::path op(out);
  if (op.has_parent_path()) fs::create_directories(op.parent_path());
  io::WriteFileAtomic(out, csv);
  return rows;
}

}  // namespace pulsevs::studies
