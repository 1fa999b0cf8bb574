#pragma once
// The `pulsevs` extension module (_pulsevs), one Bind* per area, each in its own file; the
// Python package (python/pulsevs/) wraps them. Every binding releases the GIL while the C++
// runs and lets pulsevs::InputError through as pulsevs.InputError (a ValueError) with the
// CLI's one-line message.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>
#include <utility>
#include <vector>

#include "core/image.h"

namespace pulsevs::python {

// Runs: Scenario (a loaded scenario file with dotted-key overrides), run, its traces and
// frames as NumPy arrays (bind_run.cc).
void BindRun(pybind11::module_& m);
// The parts on their own: renderer, estimator, controller, gain tuning, schedules, poses
// (bind_parts.cc).
void BindParts(pybind11::module_& m);
// The studies: sweep, vary, table, with their rows as columns (bind_studies.cc).
void BindStudies(pybind11::module_& m);

// {"vision.noise_sigma": 8} → [("vision.noise_sigma", "8")]: each value as JSON text, which is
// YAML, for sim::LoadScenario's overrides (validated exactly as a file's keys are).
std::vector<std::pair<std::string, std::string>> DottedOverrides(const pybind11::dict& kw);

// An Image8 handed to NumPy without a copy, the array owning it: (H, W) uint8 gray or
// (H, W, 3) RGB (bind_run.cc).
pybind11::array ImageArray(Image8&& image);

}  // namespace pulsevs::python
