#include "studies/sweep_output.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <utility>

#include "control/pbvs.h"
#include "core/error.h"
#include "io/file.h"
#include "io/output_set.h"
#include "io/text.h"
#include "studies/sweep_internal.h"

namespace pulsevs::studies {

using sim::RunOutcome;

namespace {

namespace fs = std::filesystem;

using internal::CaseFields;
using internal::Fnv1a;
using internal::GridLine;
using internal::ImageFields;
using internal::Runs;

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot read file");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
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

std::string ManifestText(const Study& s, const std::vector<GridPoint>& grid) {
  nlohmann::ordered_json j;
  j["pulsevs_sweep"] = 1;
  j["study"] = fs::absolute(s.path).lexically_normal().string();
  j["base"] = fs::absolute(s.base_path).lexically_normal().string();
  j["fingerprint"] = s.fingerprint;
  if (!s.overrides.empty()) {  // (the keys set over the study file's, as YAML text)
    nlohmann::ordered_json o = nlohmann::ordered_json::object();
    for (const auto& [k, v] : s.overrides) o[k] = v;
    j["overrides"] = o;
  }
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

// Whether `dir` is missing or holds nothing but the hidden entries of an output set
// (io/output_set.h: a staging folder left by a killed command, which the set removes).
bool EmptyButOurs(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return true;
  for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
    if (!io::IsOutputSetEntry(e.path().filename().string())) return false;
  }
  return true;
}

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
  // Nothing is written through a symbolic link out of the folder.
  for (const char* rel : {"parts", "sweep.json", "results.csv", "timing.csv"}) {
    io::CheckNoLinkBelow("sweep", out, rel);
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
    prefix += ',';  // (not "," + ImageFields(p): GCC 12's -Wrestrict false positive)
    prefix += ImageFields(p);
    prefix += ',';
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

}  // namespace

namespace internal {

// DIR new or empty (sweep.json is written) or a sweep to resume; DIR/parts without the
// leftovers of runs killed while writing.
void PrepareOutDir(const Study& s, const SweepOptions& o, const std::vector<GridPoint>& grid) {
  const fs::path dir(o.out_dir);
  CheckOutDir(o.out_dir);
  std::error_code ec;
  const bool empty = EmptyButOurs(dir);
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

Runs SelectRuns(const Study& s, const std::vector<GridPoint>& grid, const SweepOptions& o) {
  Runs r;
  r.study = &s;
  r.parts = fs::path(o.out_dir) / "parts";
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

void WritePart(const fs::path& parts, const GridPoint& p, const RunOutcome& r) {
  const std::string rows = RowsFor(p, r);
  io::WriteFileAtomic(PartPath(parts, p.index).string(), rows);
  io::WriteFileAtomic(HashPath(parts, p.index).string(), Fnv1a(rows) + "\n");
}

// DIR/results.csv: the shard's rows in run id order, from the parts on disk. Returns its text.
std::string CollectParts(const Runs& runs, const fs::path& dir) {
  std::string csv = SweepCsvHeader();
  for (const GridPoint* p : runs.mine) {
    std::string part;
    const std::string problem = PartProblem(*runs.study, runs.parts, *p, &part);
    if (!problem.empty()) {
      throw std::runtime_error("sweep: " + PartPath(runs.parts, p->index).string() + ": " +
                               problem + " (changed while the sweep ran?)");
    }
    csv += part;
  }
  io::WriteFileAtomic((dir / "results.csv").string(), csv);
  return csv;
}

// DIR/timing.csv: wall and CPU seconds of each run made now, in run id order.
void WriteTiming(const Runs& runs, const std::vector<JobTiming>& timing, const fs::path& dir) {
  std::map<int, JobTiming> timings;
  for (std::size_t i = 0; i < runs.todo.size(); ++i) {
    if (timing[i].ran) timings[runs.todo[i]->index] = timing[i];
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

}  // namespace internal

std::string SweepCsvHeader() {
  return "run_id,phi_xf_deg,phi_yf_deg,phi_z_deg,mode,noise_sigma,blur_sigma_px,latency_frames,"
         "drop_probability,seed,status,n_ticks,frames,frames_invalid,epsilon_table,delta_table,"
         "epsilon_table_estimated,delta_table_estimated,epsilon_table_vs_ideal,"
         "delta_table_vs_ideal,final_translation_error_m,final_rotation_error_rad,"
         "convergence_time_s,first_turn\n";
}

std::string SweepReportJson(const std::string& study, const SweepOptions& o, const SweepReport& r) {
  nlohmann::ordered_json j;
  j["study"] = study;
  j["out"] = o.out_dir;
  j["results"] = o.out_dir + "/results.csv";
  j["grid_points"] = r.grid_points;
  j["shard"] = std::to_string(o.shard_k) + "/" + std::to_string(o.shard_n);
  j["shard_points"] = r.shard_points;
  j["skipped_finished"] = r.skipped;
  j["ran"] = r.ran;
  j["rows"] = r.rows;
  j["jobs"] = o.jobs;
  j["wall_s"] = r.wall_s;
  j["runs_per_minute"] = r.runs_per_minute;
  j["cpu_s"] = r.cpu_s;
  j["cpu_s_per_run"] = r.cpu_s_per_run;
  j["workers"] = r.workers;
  j["peak_rss_mib_per_worker"] = static_cast<double>(r.peak_rss_kib) / 1024.0;
  return j.dump(2);
}

int MergeSweepCsv(const std::vector<std::string>& inputs, const std::string& out) {
  if (inputs.empty()) throw InputError("merge: no input CSV files");
  std::string header;
  // run id -> (input, its rows in order)
  std::map<long, std::pair<std::string, std::string>> runs;
  for (const std::string& in : inputs) {
    if (const std::string why = io::NotCommittedReason(in); !why.empty()) {
      throw InputError("merge: " + in + ": " + why);
    }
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
