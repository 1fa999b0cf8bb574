// Runs from Python (bindings.h): a scenario as loaded, with dotted-key overrides; one run, kept
// in memory, with its summary, and its traces and frame logs handed over as NumPy arrays in one
// copy (from io::NumericTable's numbers, never through text); the CLI's files when asked.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/enum_names.h"
#include "core/error.h"
#include "io/file.h"
#include "io/numeric_table.h"
#include "io/output_set.h"
#include "io/png_io.h"
#include "io/target_io.h"
#include "python/bindings.h"
#include "sim/run_scenario.h"
#include "sim/scenario.h"

namespace py = pybind11;

namespace pulsevs::python {

std::vector<std::pair<std::string, std::string>> DottedOverrides(const py::dict& kw) {
  const py::object dumps = py::module_::import("json").attr("dumps");
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& [key, value] : kw) {
    out.emplace_back(py::cast<std::string>(key),
                     py::cast<std::string>(dumps(py::reinterpret_borrow<py::object>(value))));
  }
  return out;
}

// An Image8 handed to NumPy without a copy: the array owns it.
py::array ImageArray(Image8&& image) {
  auto* owned = new Image8(std::move(image));
  py::capsule base(owned, [](void* p) { delete static_cast<Image8*>(p); });
  const py::ssize_t h = owned->height, w = owned->width, c = owned->channels;
  if (c == 1)
    return py::array_t<std::uint8_t>({h, w}, {w, py::ssize_t{1}}, owned->data.data(), base);
  return py::array_t<std::uint8_t>({h, w, c}, {w * c, c, py::ssize_t{1}}, owned->data.data(), base);
}

namespace {

// A scenario as loaded (sim::ScenarioFile), immutable from Python.
struct Scenario {
  sim::ScenarioFile file;
};

// One run, as sim::RunScenario left it, with the folder its files (or only its dumped images)
// went to ("" when none).
struct Run {
  std::shared_ptr<const sim::ScenarioFile> scenario;
  std::shared_ptr<const sim::RunOutcome> outcome;
  std::string out_dir, images_dir;
  // Reading a table moves its spill file's position: one reader at a time (the GIL is
  // released while it reads).
  std::shared_ptr<std::mutex> reading = std::make_shared<std::mutex>();
};

Scenario LoadScenario(const std::string& path, const py::kwargs& kw) {
  const auto overrides = DottedOverrides(kw);
  py::gil_scoped_release release;
  return Scenario{sim::LoadScenario(path, overrides)};
}

bool DumpsImages(const sim::ScenarioFile& sc) {
  return sc.vision && sc.vision->loop.dump_images_every > 0;
}

// Runs `s` in memory; with `out_dir`, writes the CLI's outputs there as one set (`pulsevs run
// --out`, with the timings unless `timings` is false); without, only dumped images are files,
// in `images_dir` (a folder the caller owns).
Run RunScenario(const Scenario& s, const std::optional<std::string>& out_dir,
                const std::string& images_dir, bool timings) {
  const auto start = std::chrono::steady_clock::now();
  py::gil_scoped_release release;
  auto sc = std::make_shared<const sim::ScenarioFile>(s.file);
  sim::RunRequest req;
  req.scenario = *sc;
  // The process's vision loop, kept between runs (sim::SharedVisionLoop).
  const sim::SharedVisionLoop shared;
  req.loops = shared.cache();
  std::optional<io::OutputSet> out;
  if (out_dir) {
    io::CheckOutputDir("run", *out_dir);  // before any work, as the CLI does
    out.emplace("run", *out_dir);
    req.out_dir = out->staging();
  } else {
    req.out_dir = images_dir;
  }
  auto r = std::make_shared<const sim::RunOutcome>(sim::RunScenario(req));
  Run run{sc, r, out_dir.value_or(""), ""};
  if (out) {
    sim::WriteRunOutputs(*sc, *r, &*out, start, timings);
    run.images_dir = DumpsImages(*sc) ? *out_dir + "/images" : "";
  } else {
    run.images_dir = DumpsImages(*sc) ? images_dir + "/images" : "";
  }
  return run;
}

// A 1-D array of fixed-width unicode strings (NumPy's '<U'), the names of the codes.
py::array NameArray(const std::vector<int>& codes, const std::vector<std::string>& names) {
  std::size_t width = 1;
  for (const std::string& n : names) width = std::max(width, n.size());
  py::array a(py::dtype("<U" + std::to_string(width)),
              std::vector<py::ssize_t>{static_cast<py::ssize_t>(codes.size())});
  auto* chars = static_cast<std::uint32_t*>(a.mutable_data());
  std::memset(chars, 0, codes.size() * width * sizeof(std::uint32_t));
  for (std::size_t i = 0; i < codes.size(); ++i) {
    if (codes[i] < 0 || codes[i] >= static_cast<int>(names.size())) continue;  // an empty cell
    const std::string& n = names[static_cast<std::size_t>(codes[i])];
    for (std::size_t k = 0; k < n.size(); ++k) {
      chars[i * width + k] = static_cast<unsigned char>(n[k]);
    }
  }
  return a;
}

// The table's columns as {name: 1-D array}, in column order: numbers as float64 (NaN where the
// CSV cell is empty), integers as int64, names as '<U' strings ('' where empty). The rows are
// read once, straight into the arrays (one copy), without the GIL.
py::dict ColumnArrays(io::NumericTable* table, std::mutex* reading) {
  using Kind = io::NumericTable::Kind;
  const auto& cols = table->columns();
  const std::size_t n = table->rows();
  std::vector<py::array> arrays(cols.size());
  std::vector<double*> numbers(cols.size(), nullptr);
  std::vector<std::int64_t*> integers(cols.size(), nullptr);
  std::vector<std::vector<int>> codes(cols.size());
  for (std::size_t c = 0; c < cols.size(); ++c) {
    if (cols[c].kind == Kind::kNumber) {
      py::array_t<double> a(n);
      numbers[c] = a.mutable_data();
      arrays[c] = a;
    } else if (cols[c].kind == Kind::kInteger) {
      py::array_t<std::int64_t> a(n);
      integers[c] = a.mutable_data();
      arrays[c] = a;
    } else {
      codes[c].resize(n);
    }
  }
  {
    py::gil_scoped_release release;
    const std::lock_guard<std::mutex> lock(*reading);
    std::size_t row = 0;
    table->ForEachRow([&](const double* cells) {
      for (std::size_t c = 0; c < cols.size(); ++c) {
        const double v = cells[c];
        if (numbers[c] != nullptr) {
          numbers[c][row] = v;
        } else if (integers[c] != nullptr) {
          integers[c][row] = std::isfinite(v) ? std::llround(v) : 0;
        } else {
          codes[c][row] = std::isfinite(v) ? static_cast<int>(v) : -1;
        }
      }
      ++row;
    });
  }
  py::dict out;
  for (std::size_t c = 0; c < cols.size(); ++c) {
    out[py::str(cols[c].name)] =
        cols[c].kind == Kind::kName ? NameArray(codes[c], cols[c].names) : arrays[c];
  }
  return out;
}

// "gain, pwm": what a run has (traces: every mode traced; frames: every mode logged).
template <class Names>
std::string Listed(const Names& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out.empty() ? "none" : out;
}

py::dict Trace(const Run& run, const std::string& mode) {
  sim::TraceWriter* w = run.outcome->traces ? run.outcome->traces->Find(mode) : nullptr;
  if (w == nullptr) {
    const auto traced =
        run.outcome->traces ? run.outcome->traces->Modes() : std::vector<std::string>{};
    throw InputError("trace: no mode '" + mode + "' in this run (its traces: " + Listed(traced) +
                     ")");
  }
  return ColumnArrays(&w->table(), run.reading.get());
}

py::dict Frames(const Run& run, const std::string& mode) {
  if (!run.scenario->vision) {
    throw InputError("frames: the run has no vision section (frames are logged through images)");
  }
  const auto it = run.outcome->frames.find(mode);
  if (it == run.outcome->frames.end()) {
    std::vector<std::string> logged;
    for (const auto& [name, rows] : run.outcome->frames) logged.push_back(name);
    throw InputError("frames: no mode '" + mode +
                     "' in this run (its frame logs: " + Listed(logged) + ")");
  }
  return ColumnArrays(it->second.get(), run.reading.get());
}

py::dict Timing(const Run& run) {
  const sim::RunOutcome& r = *run.outcome;
  py::dict d;
  d["loop_wall_s"] = r.wall_s;
  d["simulated_s"] = r.simulated_s;
  d["real_time_factor"] = r.real_time_factor;
  if (run.scenario->vision) {
    d["render_s"] = r.render_s;
    d["vision_s"] = r.vision_s;
    d["gl_renderer"] = r.gl_renderer;
  }
  return d;
}

// An 8-bit PNG as a NumPy array: (height, width) gray or (height, width, 3) RGB.
py::array ReadPngArray(const std::string& path) {
  Image8 img;
  {
    py::gil_scoped_release release;
    img = io::ReadPng(path);
  }
  return ImageArray(std::move(img));
}

void BindScenario(py::module_& m) {
  py::class_<Scenario>(m, "Scenario",
                       "A scenario file as loaded and validated (sim::ScenarioFile); immutable.")
      .def(py::init(&LoadScenario), py::arg("path"),
           "Scenario(path, **overrides): load_scenario's twin.")
      .def_property_readonly("name", [](const Scenario& s) { return s.file.name; })
      .def_property_readonly("path", [](const Scenario& s) { return s.file.path; })
      .def_property_readonly("modes",
                             [](const Scenario& s) {
                               std::vector<std::string> v;
                               for (auto mode : s.file.options.modes) v.emplace_back(NameOf(mode));
                               return v;
                             })
      .def_property_readonly("has_vision",
                             [](const Scenario& s) { return s.file.vision.has_value(); })
      .def_property_readonly("has_robot",
                             [](const Scenario& s) { return s.file.robot.has_value(); })
      .def_property_readonly("dumps_images", [](const Scenario& s) { return DumpsImages(s.file); })
      .def("__repr__", [](const Scenario& s) {
        return "<pulsevs.Scenario '" + s.file.name + "' from '" + s.file.path + "'>";
      });
  m.def("load_scenario", &LoadScenario, py::arg("path"),
        "load_scenario(path, **overrides) -> Scenario: a scenario file with dotted-key overrides "
        "(**{'vision.noise_sigma': 8}), validated exactly as the file's keys are; ValueError with "
        "the CLI's one-line message otherwise.");
}

void BindRunClass(py::module_& m) {
  py::class_<Run>(m, "_Run", "One run as the C++ keeps it (pulsevs.Run wraps it).")
      .def_property_readonly(
          "summary_json",
          [](const Run& r) { return sim::SummaryJson(*r.scenario, *r.outcome).dump(); })
      .def_property_readonly("modes",
                             [](const Run& r) {
                               std::vector<std::string> v;
                               for (const auto& mr : r.outcome->experiment.runs)
                                 v.emplace_back(NameOf(mr.mode));
                               return v;
                             })
      .def_property_readonly("traced",
                             [](const Run& r) {
                               return r.outcome->traces ? r.outcome->traces->Modes()
                                                        : std::vector<std::string>{};
                             })
      .def_readonly("out_dir", &Run::out_dir)
      .def_readonly("images_dir", &Run::images_dir)
      .def("trace", &Trace, py::arg("mode"))
      .def("frames", &Frames, py::arg("mode"))
      .def_property_readonly("timing", &Timing);
  m.def("_run", &RunScenario, py::arg("scenario"), py::arg("out_dir"), py::arg("images_dir"),
        py::arg("timings"));
  m.def("assets_dir", &io::AssetsRoot,
        "assets_dir() -> str: where cameras, targets, robots and scenarios are found by name "
        "($PULSEVS_ASSETS, else the install's or the source tree's assets).");
  m.def("_set_assets_root", &io::SetAssetsRoot, py::arg("dir"));
  m.def("read_png", &ReadPngArray, py::arg("path"),
        "read_png(path) -> ndarray: an 8-bit PNG, (H, W) gray or (H, W, 3) RGB, uint8.");
}

}  // namespace

void BindRun(py::module_& m) {
  BindScenario(m);
  BindRunClass(m);
}

}  // namespace pulsevs::python
