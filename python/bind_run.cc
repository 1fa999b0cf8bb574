// Runs from Python (bindings.h): a scenario as loaded, with dotted-key overrides; one run with
// its summary. WORK IN PROGRESS (issue 24): traces come back through the run's CSV files.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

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

Scenario LoadScenario(const std::string& path, const py::kwargs& kw) {
  const auto overrides = DottedOverrides(kw);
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

void BindRun(py::module_& m) {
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

}  // namespace pulsevs::python
