// The studies from Python (bindings.h): sweep, vary and the paper's table, each returning its
// rows as columns (1-D NumPy arrays), parsed from the CSV text the study made in memory, the
// very text the CLI writes: numbers are shortest round-trip text, so the arrays equal the
// CLI's files bit for bit.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "io/file.h"
#include "io/output_set.h"
#include "python/bindings.h"
#include "sim/scenario.h"
#include "studies/sweep.h"
#include "studies/table.h"
#include "studies/table_vision.h"
#include "studies/vary.h"

namespace py = pybind11;

namespace pulsevs::python {
namespace {

// A column's type: as the study's CSV defines it (Schema), or inferred from its cells (vary's
// columns): int64 if every cell is an integer, bool if every cell is true or false, float64
// if every cell is a number, empty or null (NaN), else text.
enum class Kind { kInfer, kInt, kFloat, kBool, kText };

// The kinds of a CSV's columns: the int64 and the text ones by name, the rest `other`.
struct Schema {
  std::vector<std::string> ints, texts;
  Kind other = Kind::kInfer;
  Kind Of(const std::string& name) const {
    if (std::find(ints.begin(), ints.end(), name) != ints.end()) return Kind::kInt;
    if (std::find(texts.begin(), texts.end(), name) != texts.end()) return Kind::kText;
    return other;
  }
};
// sweep's results.csv (studies/sweep_output.cc), table.csv, table --vision's table.csv, vary's
// results.csv (the varied keys' and the summary's fields inferred).
const Schema kSweep{
    {"run_id", "latency_frames", "seed", "n_ticks", "frames", "frames_invalid", "first_turn"},
    {"mode", "status"},
    Kind::kFloat};
const Schema kTable{{"n_ticks"}, {"mode"}, Kind::kFloat};
const Schema kVisionTable{{"seeds", "frames", "frames_invalid", "converged"},
                          {"mode", "note", "visibility"},
                          Kind::kFloat};
const Schema kVary{{"variant"}, {"mode"}, Kind::kInfer};

struct Column {
  std::string name;
  Kind kind = Kind::kInfer;
  std::vector<std::string> cells;
  std::vector<double> f;
  std::vector<std::int64_t> i;
  std::vector<bool> b;
};

// RFC 4180 (io::CsvField's quoting: a field in quotes, "" for a quote): rows of fields.
std::vector<std::vector<std::string>> SplitCsv(const std::string& csv) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> row;
  std::string field;
  bool quoted = false;
  for (std::size_t k = 0; k < csv.size(); ++k) {
    const char c = csv[k];
    if (quoted) {
      if (c != '"') {
        field += c;
      } else if (k + 1 < csv.size() && csv[k + 1] == '"') {
        field += '"';
        ++k;
      } else {
        quoted = false;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      row.push_back(std::move(field));
      field.clear();
    } else if (c == '\n') {
      row.push_back(std::move(field));
      field.clear();
      rows.push_back(std::move(row));
      row.clear();
    } else {
      field += c;
    }
  }
  if (!field.empty() || !row.empty()) {
    row.push_back(std::move(field));
    rows.push_back(std::move(row));
  }
  return rows;
}

bool ParseInt(const std::string& s, std::int64_t* v) {
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), *v);
  return !s.empty() && ec == std::errc() && end == s.data() + s.size();
}
// A number as the CLI writes it (shortest round-trip text), or NaN for an empty or null cell.
bool ParseFloat(const std::string& s, double* v) {
  if (s.empty() || s == "null") {
    *v = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), *v);
  return ec == std::errc() && end == s.data() + s.size();
}

Kind Infer(const std::vector<std::string>& cells) {
  std::int64_t i = 0;
  double f = 0.0;
  bool all_int = true, all_bool = true, all_float = true;
  for (const std::string& s : cells) {
    all_int = all_int && ParseInt(s, &i);
    all_bool = all_bool && (s == "true" || s == "false");
    all_float = all_float && ParseFloat(s, &f);
  }
  if (cells.empty()) return Kind::kFloat;
  if (all_int) return Kind::kInt;
  if (all_bool) return Kind::kBool;
  return all_float ? Kind::kFloat : Kind::kText;
}

// Fills the column's values of its kind (inferred if not given); text stays in `cells`.
void Convert(Column* c) {
  if (c->kind == Kind::kInfer) c->kind = Infer(c->cells);
  const std::size_t n = c->cells.size();
  for (std::size_t r = 0; r < n; ++r) {
    const std::string& s = c->cells[r];
    bool ok = true;
    if (c->kind == Kind::kInt) {
      c->i.push_back(0);
      ok = ParseInt(s, &c->i.back());
    } else if (c->kind == Kind::kFloat) {
      c->f.push_back(0.0);
      ok = ParseFloat(s, &c->f.back());
    } else if (c->kind == Kind::kBool) {
      c->b.push_back(s == "true");
      ok = s == "true" || s == "false";
    }
    if (!ok) {
      throw std::runtime_error("column " + c->name + ", row " + std::to_string(r + 1) + ": '" + s +
                               "' is not of the column's type");
    }
  }
  if (c->kind != Kind::kText) c->cells.clear();
}

// The CSV's columns, in its order, each converted to its kind. Without the GIL.
std::vector<Column> Columns(const std::string& csv, const Schema& schema) {
  const std::vector<std::vector<std::string>> rows = SplitCsv(csv);
  if (rows.empty()) throw std::runtime_error("a study's CSV without a header");
  std::vector<Column> cols(rows[0].size());
  for (std::size_t k = 0; k < cols.size(); ++k) {
    cols[k].name = rows[0][k];
    cols[k].kind = schema.Of(cols[k].name);
    cols[k].cells.reserve(rows.size() - 1);
  }
  for (std::size_t r = 1; r < rows.size(); ++r) {
    if (rows[r].size() != cols.size()) {
      throw std::runtime_error("a study's CSV row " + std::to_string(r) + " has " +
                               std::to_string(rows[r].size()) + " fields, its header " +
                               std::to_string(cols.size()));
    }
    for (std::size_t k = 0; k < cols.size(); ++k) cols[k].cells.push_back(rows[r][k]);
  }
  for (Column& c : cols) Convert(&c);
  return cols;
}

// A vector's values as a 1-D array that owns them (no copy).
template <typename T>
py::array Owned(std::vector<T>&& v) {
  auto* p = new std::vector<T>(std::move(v));
  py::capsule owner(p, [](void* q) { delete static_cast<std::vector<T>*>(q); });
  return py::array_t<T>(static_cast<py::ssize_t>(p->size()), p->data(), owner);
}

// {name: 1-D array}, in the columns' order: float64, int64, bool or str (numpy's U).
py::dict ToArrays(std::vector<Column>&& cols) {
  py::dict out;
  const py::object np_array = py::module_::import("numpy").attr("array");
  for (Column& c : cols) {
    if (c.kind == Kind::kFloat) {
      out[py::str(c.name)] = Owned(std::move(c.f));
    } else if (c.kind == Kind::kInt) {
      out[py::str(c.name)] = Owned(std::move(c.i));
    } else if (c.kind == Kind::kBool) {
      py::array_t<bool> a(static_cast<py::ssize_t>(c.b.size()));
      for (std::size_t r = 0; r < c.b.size(); ++r) a.mutable_at(r) = c.b[r];
      out[py::str(c.name)] = a;
    } else {
      py::list texts(c.cells.size());
      for (std::size_t r = 0; r < c.cells.size(); ++r) texts[r] = py::str(c.cells[r]);
      out[py::str(c.name)] = np_array(texts, py::arg("dtype") = "str");
    }
  }
  return out;
}

// sweep(study, out_dir, jobs, shard, resume, overrides) -> (columns, report): the CLI's
// `pulsevs sweep STUDY --out DIR` (its outputs in DIR), the report as the CLI prints it (JSON).
py::tuple Sweep(const std::string& study, const std::string& out_dir, int jobs,
                std::pair<int, int> shard, bool resume, const py::dict& overrides) {
  const auto keys = DottedOverrides(overrides);
  std::vector<Column> cols;
  studies::SweepReport r;
  studies::SweepOptions o;
  {
    py::gil_scoped_release release;
    o.out_dir = out_dir;
    o.jobs = jobs;
    o.shard_k = shard.first;
    o.shard_n = shard.second;
    o.resume = resume;
    const std::string problem = o.Validate();
    if (!problem.empty()) throw InputError(problem);
    const studies::Study s = studies::LoadStudy(study, keys);  // all checked before anything runs
    r = studies::RunSweep(s, o);
    cols = Columns(r.results_csv, kSweep);
  }
  return py::make_tuple(ToArrays(std::move(cols)), studies::SweepReportJson(study, o, r));
}

// Writes `files` (name, text) into `dir` as one output set (io/output_set.h), as the CLI does.
void WriteSet(const char* command, const std::string& dir,
              const std::vector<std::pair<const char*, const std::string*>>& files) {
  io::OutputSet out(command, dir);
  for (const auto& [name, text] : files) io::WriteFileAtomic(out.Path(name), *text);
  out.Commit();
}

// vary(study, out_dir) -> (columns, table.md): the CLI's `pulsevs vary STUDY --out DIR`
// (results.csv and table.md in DIR when out_dir is not empty).
py::tuple Vary(const std::string& study, const std::string& out_dir) {
  std::vector<Column> cols;
  studies::VaryResults r;
  {
    py::gil_scoped_release release;
    const studies::VaryStudy s = studies::LoadVaryStudy(study);  // every variant validated first
    if (!out_dir.empty()) io::CheckOutputDir("vary", out_dir);
    r = studies::RunVary(s);
    if (!out_dir.empty())
      WriteSet("vary", out_dir, {{"results.csv", &r.csv}, {"table.md", &r.table_md}});
    cols = Columns(r.csv, kVary);
  }
  return py::make_tuple(ToArrays(std::move(cols)), r.table_md);
}

// table(vision, scenario, index, seeds, jobs, out_dir) -> (columns, table.md): the CLI's
// `pulsevs table` (ideal pose) or `pulsevs table --vision` (out_dir required there).
py::tuple Table(bool vision, const std::string& scenario, const std::string& index, int seeds,
                int jobs, const std::string& out_dir) {
  std::vector<Column> cols;
  std::string csv, markdown;
  {
    py::gil_scoped_release release;
    if (index != "table" && index != "literal") {
      throw InputError("table: --index: expected table or literal, got '" + index + "'");
    }
    if (vision) {
      studies::VisionTableOptions o;
      o.scenario = scenario;
      o.seeds = seeds;
      o.jobs = jobs;
      o.out_dir = out_dir;
      studies::VisionTable t = studies::RunVisionTable(o);  // commits table.csv, table.md
      csv = std::move(t.csv);
      markdown = std::move(t.markdown);
    } else {
      const sim::ScenarioFile sc =
          scenario.empty() ? sim::PaperScenario() : sim::LoadScenario(scenario);
      if (!out_dir.empty()) io::CheckOutputDir("table", out_dir);
      studies::PaperTable t = studies::MakePaperTable(sc, index == "literal");
      if (!out_dir.empty())
        WriteSet("table", out_dir, {{"table.csv", &t.csv}, {"table.md", &t.markdown}});
      csv = std::move(t.csv);
      markdown = std::move(t.markdown);
    }
    cols = Columns(csv, vision ? kVisionTable : kTable);
  }
  return py::make_tuple(ToArrays(std::move(cols)), markdown);
}

}  // namespace

void BindStudies(py::module_& m) {
  m.def("_sweep", &Sweep, py::arg("study"), py::arg("out_dir"), py::arg("jobs"), py::arg("shard"),
        py::arg("resume"), py::arg("overrides"),
        "pulsevs sweep STUDY --out OUT_DIR: (columns of results.csv, the CLI's report).");
  m.def("_vary", &Vary, py::arg("study"), py::arg("out_dir"),
        "pulsevs vary STUDY [--out OUT_DIR]: (columns of results.csv, table.md).");
  m.def("_table", &Table, py::arg("vision"), py::arg("scenario"), py::arg("index"),
        py::arg("seeds"), py::arg("jobs"), py::arg("out_dir"),
        "pulsevs table [--vision]: (columns of table.csv, table.md).");
}

}  // namespace pulsevs::python
