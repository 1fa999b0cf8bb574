// The `pulsevs` Python module (pybind11), thin over sim/: scenarios with dotted-key overrides
// validated as the files are, one run with its summary (summary.json's dict) and traces.
// Bad input raises ValueError with the CLI's one-line message; the GIL is released while the
// C++ runs. WORK IN PROGRESS (issue 24): traces come back through the run's CSV files (one
// copy too many), sweeps, vary, tables and the parts on their own are not bound yet.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"
#include "io/file.h"
#include "sim/run_scenario.h"
#include "sim/scenario.h"

namespace py = pybind11;

namespace pulsevs::python {
namespace {

// A scenario as loaded (sim::ScenarioFile), immutable from Python.
struct Scenario {
  sim::ScenarioFile file;
};

// One run: its summary (JSON text) and the folder its files were written to.
struct Run {
  std::string summary_json;
  std::string dir;
};

// {"vision.noise_sigma": 8} → [("vision.noise_sigma", "8")]: each value as JSON, which is YAML.
std::vector<std::pair<std::string, std::string>> Overrides(const py::kwargs& kw) {
  const py::object dumps = py::module_::import("json").attr("dumps");
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& [key, value] : kw) {
    out.emplace_back(py::cast<std::string>(key),
                     py::cast<std::string>(dumps(py::reinterpret_borrow<py::object>(value))));
  }
  return out;
}

Scenario LoadScenario(const std::string& path, const py::kwargs& kw) {
  const auto overrides = Overrides(kw);
  py::gil_scoped_release release;
  return Scenario{sim::LoadScenario(path, overrides)};
}

Run RunScenarioInto(const Scenario& s, const std::string& out_dir) {
  py::gil_scoped_release release;
  sim::RunRequest req;
  req.scenario = s.file;
  std::filesystem::create_directories(out_dir);
  req.out_dir = out_dir;
  const sim::RunOutcome r = sim::RunScenario(req);
  r.WriteFiles(out_dir);
  return Run{sim::SummaryJson(s.file, r).dump(), out_dir};
}

}  // namespace
}  // namespace pulsevs::python

PYBIND11_MODULE(_pulsevs, m) {
  using namespace pulsevs::python;
  m.doc() = "pulse-modulated visual servoing (PWM and PFM in fully decoupled PBVS)";
  py::register_exception<pulsevs::InputError>(m, "InputError", PyExc_ValueError);
  py::class_<Scenario>(m, "Scenario")
      .def_property_readonly("name", [](const Scenario& s) { return s.file.name; })
      .def_property_readonly("path", [](const Scenario& s) { return s.file.path; });
  py::class_<Run>(m, "Run")
      .def_readonly("summary_json", &Run::summary_json)
      .def_readonly("dir", &Run::dir);
  m.def("load_scenario", &LoadScenario, py::arg("path"),
        "Loads a scenario file with dotted-key overrides (load_scenario(p, **{'vision.seed': 2})),"
        " validated exactly as the file is; ValueError with the CLI's message otherwise.");
  m.def("_run_into", &RunScenarioInto, py::arg("scenario"), py::arg("out_dir"));
}
