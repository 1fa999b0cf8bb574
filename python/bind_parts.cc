// The parts' bindings (bindings.h). WORK IN PROGRESS (issue 24).
#include "python/bindings.h"

namespace pulsevs::python {

void BindParts(pybind11::module_&) {}

}  // namespace pulsevs::python
