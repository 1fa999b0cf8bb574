// The `pulsevs` extension module: its exception and each area's bindings (bindings.h).
#include <pybind11/pybind11.h>

#include "core/error.h"
#include "python/bindings.h"

namespace py = pybind11;

PYBIND11_MODULE(_pulsevs, m) {
  m.doc() = "pulse-modulated visual servoing (PWM and PFM in fully decoupled PBVS), in C++";
  py::register_exception<pulsevs::InputError>(m, "InputError", PyExc_ValueError).doc() =
      "Bad input (a file, key or value): the CLI's one-line message, without 'pulsevs: error: '. "
      "A ValueError.";
  pulsevs::python::BindRun(m);
  pulsevs::python::BindParts(m);
  pulsevs::python::BindStudies(m);
}
