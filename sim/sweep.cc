#include "sim/sweep.h"

#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/resource.h>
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
#include "io/target_io.h"
#include "io/text.h"
#include "io/yaml_util.h"
#include "renderer/renderer.h"
#include "sim/run_scenario.h"

namespace pulsevs::sim {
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

// An empty CSV field for values that do not exist (never "nan" or "null").
std::string Field(double v) { return std::isfinite(v) ? io::Num(v) : std::string(); }

std::string ShowNumber(double v) { return io::Num(v); }

// A list of numbers under grid.<key>, each within [lo, hi], without duplicates.
std::vector<double> NumberAxis(const io::YamlMap& g, const std::string& key, double lo, double hi,
                               double fallback, bool hi_open = false) {
  if (!g.Has(key)) {
    g.GetDouble(key, 0.0);  // marks the key as read
    return {fallback};
  }
  const std::vector<double> v = g.GetDoubles(key);
  if (v.empty()) g.Fail(key, "expected a non-empty list of numbers, got []");
  std::set<double> seen;
  for (double x : v) {
    const bool ok = x >= lo && (hi_open ? x < hi : x <= hi);
    if (!ok) {
      std::string msg =
          "expected values in [" + ShowNumber(lo) + ", " + ShowNumber(hi) + (hi_open ? ")" : "]");
      msg += ", got ";
      msg += ShowNumber(x);
      g.Fail(key, msg);
    }
    if (!seen.insert(x).second) {
      std::string msg = "duplicate value ";
      msg += ShowNumber(x);
      g.Fail(key, msg);
    }
  }
  return v;
}

bool IsWholeNumber(double x) { return std::floor(x) == x; }

std::uint64_t ToSeed(const io::YamlMap& g, const std::string& key, double x) {
  if (!IsWholeNumber(x) || x < 0 || x > 2147483647.0) {
    std::string msg = "expected non-negative integer seeds, got ";
    msg += ShowNumber(x);
    g.Fail(key, msg);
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
    add(control::ToString(m.mode));
    add(ImageFields(p));
    add(control::ToString(m.result.status));
    add(std::to_string(m.result.ticks));
    add(std::to_string(m.result.frames));
    add(std::to_string(m.result.frames_invalid));
    add(Field(m.ripple_table.epsilon));
    add(Field(m.ripple_table.delta));
    add(Field(est ? m.ripple_table_estimated.epsilon : nan));
    add(Field(est ? m.ripple_table_estimated.delta : nan));
    add(Field(est ? m.ripple_table_vs_ideal.epsilon : nan));
    add(Field(est ? m.ripple_table_vs_ideal.delta : nan));
    const control::ErrorNorms e = control::ErrorNormsOf(m.result.X_CsC_final);
    add(Field(e.translation_m));
    add(Field(e.rotation_rad));
    add(Field(m.result.convergence_time_s >= 0 ? m.result.convergence_time_s : nan));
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
  j["grid_points"] = grid.size();
  std::string modes;
  for (control::Modulation m : s.modes) {
    if (!modes.empty()) modes += ',';
    modes += control::ToString(m);
  }
  j["modes"] = modes;
  j["columns"] = SweepCsvHeader().substr(0, SweepCsvHeader().size() - 1);
  return j.dump(2) + "\n";
}

bool IsTemporary(const fs::path& p) { return p.filename().string().starts_with("."); }

}  // namespace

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
         "convergence_time_s\n";
}

Study LoadStudy(const std::string& path) {
  const io::YamlMap root = io::YamlMap::LoadFile(path);
  Study s;
  s.path = path;
  const std::string base_rel = root.GetString("base");
  fs::path bp(base_rel);
  if (bp.is_relative()) bp = fs::path(path).parent_path() / bp;
  s.base_path = bp.lexically_normal().string();
  if (!fs::is_regular_file(s.base_path)) {
    root.Fail("base", "no such scenario file '" + base_rel + "' (resolved to " + s.base_path + ")");
  }
  s.base = LoadScenario(s.base_path);
  s.base.path = s.base_path;
  const bool vision = s.base.vision.has_value();

  const io::YamlMap g = root.GetMap("grid");
  // cases
  if (g.Has("cases")) {
    const YAML::Node n = g.GetNode("cases");
    if (!n.IsSequence() || n.size() == 0) {
      g.Fail("cases", "expected a non-empty list of [phi_xf, phi_yf, phi_z] (deg)");
    }
    for (std::size_t i = 0; i < n.size(); ++i) {
      std::vector<double> a;
      bool ok = n[i].IsSequence() && n[i].size() == 3;
      for (std::size_t k = 0; ok && k < 3; ++k) {
        double x = 0.0;
        ok = n[i][k].IsScalar() && YAML::convert<double>::decode(n[i][k], x) && std::isfinite(x);
        a.push_back(x);
      }
      if (!ok) {
        YAML::Emitter e;
        e << YAML::Flow << n[i];
        g.Fail("cases", "expected element " + std::to_string(i) +
                            " to be [phi_xf, phi_yf, phi_z] in degrees, got " + e.c_str());
      }
      const control::PaperCase c{a[0], a[1], a[2]};
      for (const control::PaperCase& o : s.cases) {
        if (o.phi_xf_deg == c.phi_xf_deg && o.phi_yf_deg == c.phi_yf_deg &&
            o.phi_z_deg == c.phi_z_deg) {
          g.Fail("cases", "duplicate case " + CaseText(c));
        }
      }
      s.cases.push_back(c);
    }
  } else {
    g.GetDouble("cases", 0.0);  // marks the key as read
    if (!s.base.paper_case && !s.base.initial_pose) {
      g.Fail("cases", "missing: the base scenario " + s.base_path + " has no initial pose");
    }
  }
  // modes
  if (g.Has("modes")) {
    for (const std::string& m : g.GetStrings("modes")) {
      control::Modulation mod;
      if (!control::ParseModulation(m, &mod)) {
        g.Fail("modes", "expected gain, pwm, pfm or pfm-grid, got '" + m + "'");
      }
      if (std::find(s.modes.begin(), s.modes.end(), mod) != s.modes.end()) {
        g.Fail("modes", "duplicate mode '" + m + "'");
      }
      s.modes.push_back(mod);
    }
    if (s.modes.empty()) g.Fail("modes", "expected a non-empty list of modes");
  } else {
    g.GetString("modes", "");
    s.modes = s.base.options.modes;
  }
  // vision axes
  const VisionSettings vdef = vision ? *s.base.vision : VisionSettings{};
  for (const char* key : {"noise_sigma", "blur_sigma_px", "drop_probability", "seeds"}) {
    if (!vision && g.Has(key)) {
      g.Fail(key, "the base scenario " + s.base_path +
                      " has no vision section (image noise, blur, drops and seeds need one)");
    }
  }
  s.noise_sigma = NumberAxis(g, "noise_sigma", 0.0, 255.0, vdef.noise_sigma);
  s.blur_sigma_px = NumberAxis(g, "blur_sigma_px", 0.0, 20.0, vdef.blur_sigma_px);
  s.drop_probability = NumberAxis(g, "drop_probability", 0.0, 1.0, vdef.drop_probability, true);
  for (double x : NumberAxis(g, "latency_frames", 0.0, 1000.0, s.base.options.latency_frames)) {
    if (!IsWholeNumber(x)) {
      std::string msg = "expected whole numbers of frames, got ";
      msg += ShowNumber(x);
      g.Fail("latency_frames", msg);
    }
    s.latency_frames.push_back(static_cast<int>(x));
  }
  // seeds: a list or {first, count}
  if (g.Has("seeds")) {
    const YAML::Node n = g.GetNode("seeds");
    if (n.IsMap()) {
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
      for (int k = 0; k < count; ++k) s.seeds.push_back(static_cast<std::uint64_t>(first) + k);
    } else {
      for (double x : NumberAxis(g, "seeds", 0.0, 2147483647.0, 0.0)) {
        s.seeds.push_back(ToSeed(g, "seeds", x));
      }
    }
  } else {
    g.GetDouble("seeds", 0.0);
    s.seeds = {vdef.seed};
  }
  g.CheckNoUnknownKeys();
  if (root.Has("max_time_s")) {
    const double t = root.GetDouble("max_time_s");
    if (!(t > 0.0 && t <= 1e5)) {
      std::string msg = "expected a duration in (0, 1e5] s, got ";
      msg += ShowNumber(t);
      root.Fail("max_time_s", msg);
    }
    s.max_time_s = t;
  } else {
    root.GetDouble("max_time_s", 0.0);
  }
  root.CheckNoUnknownKeys();

  // Everything a run loads, checked now (nothing is created on bad input).
  if (vision) {
    io::LoadTarget(s.base.vision->target);
    io::LoadCamera(ResolveCameraPath(s.base.vision->camera));
  }
  const std::vector<GridPoint> grid = EnumerateGrid(s);
  if (grid.size() > 999999) {
    throw InputError(path + ": grid: " + std::to_string(grid.size()) +
                     " runs; at most 999999 per study");
  }
  std::string key = SweepCsvHeader();
  key += ReadText(path);
  key += '\0';
  key += ReadText(s.base_path);
  for (const GridPoint& p : grid) {
    const ScenarioFile sc = ScenarioFor(s, p);
    const std::string problem = sc.options.Validate();
    if (!problem.empty()) throw InputError(path + ": grid point " + GridLine(p) + ": " + problem);
    key += GridLine(p);
    key += '\n';
  }
  s.fingerprint = Fnv1a(key);
  return s;
}

std::vector<GridPoint> EnumerateGrid(const Study& s) {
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
    sc.vision->noise_sigma = p.noise_sigma;
    sc.vision->blur_sigma_px = p.blur_sigma_px;
    sc.vision->drop_probability = p.drop_probability;
    sc.vision->seed = p.seed;
    sc.vision->dump_images_every = 0;
  }
  return sc;
}

SweepReport RunSweep(const Study& s, const SweepOptions& o) {
  if (o.jobs < 1 || o.jobs > 256) {
    throw InputError("sweep: --jobs: expected 1 to 256 workers, got " + std::to_string(o.jobs));
  }
  if (o.shard_n < 1 || o.shard_k < 1 || o.shard_k > o.shard_n) {
    throw InputError("sweep: --shard: expected K/N with 1 <= K <= N, got " +
                     std::to_string(o.shard_k) + "/" + std::to_string(o.shard_n));
  }
  const std::vector<GridPoint> grid = EnumerateGrid(s);
  const std::string manifest = ManifestText(s, grid);
  const fs::path dir(o.out_dir);
  const fs::path parts = dir / "parts";
  std::error_code ec;
  const bool exists = fs::exists(dir, ec);
  if (exists && !fs::is_directory(dir, ec)) {
    throw InputError("sweep: --out " + o.out_dir + ": exists and is not a directory");
  }
  const bool empty = !exists || fs::is_empty(dir, ec);
  if (!empty) {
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
      old = nlohmann::json::parse(ReadText(mf.string()));
    } catch (const nlohmann::json::exception&) {
      throw InputError("sweep: --resume: " + mf.string() + ": unreadable");
    }
    if (!old.contains("fingerprint") || old["fingerprint"] != s.fingerprint) {
      throw InputError("sweep: --resume: " + o.out_dir +
                       " holds a different sweep (the study, its base scenario or the "
                       "program's columns changed since: fingerprint " +
                       (old.contains("fingerprint") ? old["fingerprint"].dump() : "none") +
                       ", now \"" + s.fingerprint + "\")");
    }
  }
  fs::create_directories(parts);
  if (empty) io::WriteFileAtomic((dir / "sweep.json").string(), manifest);
  // Leftovers of runs killed while writing.
  for (const auto& e : fs::directory_iterator(parts)) {
    if (IsTemporary(e.path())) fs::remove(e.path(), ec);
  }

  SweepReport rep;
  rep.grid_points = static_cast<int>(grid.size());
  std::vector<const GridPoint*> mine, todo;
  for (const GridPoint& p : grid) {
    if (p.index % o.shard_n != o.shard_k - 1) continue;
    mine.push_back(&p);
    if (fs::is_regular_file(parts / (RunId(p.index) + ".csv"))) {
      ++rep.skipped;
    } else {
      todo.push_back(&p);
    }
  }
  rep.shard_points = static_cast<int>(mine.size());

  const int total = static_cast<int>(todo.size());
  const int nworkers = std::min<int>(o.jobs, std::max(1, total));
  // A worker is one core: its llvmpipe context rasterises on the worker's own thread
  // instead of spawning a rasteriser thread per core of the machine (which, in N workers
  // on an N-core node, oversubscribes the cores). Mesa reads LP_NUM_THREADS when the
  // display is initialised, in the worker. The user's setting wins; the images do not
  // depend on it (tests/sweep_test.cc compares a sweep run with LP_NUM_THREADS=2).
  ::setenv("LP_NUM_THREADS", "0", /*overwrite=*/0);
  const std::unique_ptr<WorkQueue, void (*)(WorkQueue*)> q(
      WorkQueue::Create(todo.size(), /*shared=*/nworkers > 1), &WorkQueue::Destroy);
  const double cpu0 = ProcessCpuSeconds();
  const auto t0 = std::chrono::steady_clock::now();
  const auto work = [&] {
    VisionLoopCache loops;  // this worker's EGL context and texture, reused between runs
    try {
      for (;;) {
        if (q->failed.load() != 0) return;
        const std::size_t i = q->next.fetch_add(1);
        if (i >= todo.size()) return;
        const GridPoint& p = *todo[i];
        const auto w0 = std::chrono::steady_clock::now();
        const double c0 = ThreadCpuSeconds();
        RunRequest req;
        req.scenario = ScenarioFor(s, p);
        req.traces = false;
        req.loops = &loops;
        const RunOutcome r = RunScenario(req);
        io::WriteFileAtomic((parts / (RunId(p.index) + ".csv")).string(), RowsFor(p, r));
        WorkQueue::Timing& t = q->timing()[i];
        t.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
        t.cpu_s = ThreadCpuSeconds() - c0;
        t.ran = 1;
        const int n = q->done.fetch_add(1) + 1;
        if (o.progress) {  // one write(2) each: lines of different workers do not mix
          char line[96];
          std::snprintf(line, sizeof line, "\rsweep: %d/%d runs (%d done before)%s", n, total,
                        rep.skipped, n == total ? "\n" : "");
          std::fputs(line, stderr);
        }
      }
    } catch (const InputError& e) {
      q->Fail(WorkQueue::kInputError, e.what());
    } catch (const std::exception& e) {
      q->Fail(WorkQueue::kOtherError, e.what());
    }
  };
  long worker_rss_kib = 0;
  double children_cpu_s = 0.0;
  if (nworkers == 1) {
    work();
  } else {
    // Workers are processes, not threads: a driver may serialise the contexts of one
    // process (llvmpipe rasterises all of a process's contexts through one queue, so two
    // threads reached only 1.3x one), while processes share nothing but `q`.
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
        work();
        std::fflush(nullptr);
        ::_exit(0);  // no atexit handlers or destructors of the parent's state
      }
      pids.push_back(pid);
    }
    for (const pid_t pid : pids) {
      int status = 0;
      rusage u{};
      pid_t got;
      while ((got = ::wait4(pid, &status, 0, &u)) < 0 && errno == EINTR) {
      }
      if (got < 0) {
        q->Fail(WorkQueue::kOtherError, "sweep: waiting for worker process " + std::to_string(pid) +
                                            " failed: " + std::strerror(errno));
        continue;
      }
      children_cpu_s += Seconds(u.ru_utime) + Seconds(u.ru_stime);
      worker_rss_kib = std::max(worker_rss_kib, u.ru_maxrss);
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
    ::sigaction(SIGCHLD, &old_chld, nullptr);
  }
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  rep.cpu_s = ProcessCpuSeconds() - cpu0 + children_cpu_s;
  rep.ran = q->done.load();
  std::map<int, WorkQueue::Timing> timings;
  for (std::size_t i = 0; i < todo.size(); ++i) {
    if (q->timing()[i].ran) timings[todo[i]->index] = q->timing()[i];
  }
  const int failure = q->failed.load();
  // (Empty if the failing worker died between claiming the failure and writing it.)
  const std::string message =
      q->message[0] != '\0' ? std::string(q->message) : "sweep: a worker failed without a message";
  if (failure == WorkQueue::kInputError) throw InputError(message);
  if (failure != 0) throw std::runtime_error(message);

  // results.csv: this shard's rows, in run id order, from the parts on disk.
  std::string csv = SweepCsvHeader();
  for (const GridPoint* p : mine) {
    const std::string rows = ReadText((parts / (RunId(p->index) + ".csv")).string());
    for (char c : rows) rep.rows += c == '\n' ? 1 : 0;
    csv += rows;
  }
  io::WriteFileAtomic((dir / "results.csv").string(), csv);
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
  rep.cpu_s_per_run = rep.ran > 0 ? rep.cpu_s / rep.ran : 0.0;
  rep.runs_per_minute = rep.wall_s > 0 ? 60.0 * rep.ran / rep.wall_s : 0.0;
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  rep.peak_rss_kib = std::max(worker_rss_kib, u.ru_maxrss);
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

}  // namespace pulsevs::sim
