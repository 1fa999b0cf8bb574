// The fuzz targets that need the simulation library (scenario and study readers).
#include "sim/scenario.h"
#include "studies/sweep.h"
#include "tests/fuzz/fuzz_internal.h"
#include "tests/fuzz/fuzz_targets.h"

namespace pulsevs::fuzz {

using internal::Dirs;
using internal::Expect;
using internal::WriteBytes;

int FuzzScenario(const std::uint8_t* data, std::size_t size) {
  WriteBytes(Dirs().scenario, data, size);
  return Expect([] { sim::LoadScenario(Dirs().scenario.string()); });
}

int FuzzStudy(const std::uint8_t* data, std::size_t size) {
  WriteBytes(Dirs().study, data, size);
  return Expect([] { studies::LoadStudy(Dirs().study.string()); });
}

}  // namespace pulsevs::fuzz
