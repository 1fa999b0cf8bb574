// The libFuzzer entry of one target: PULSEVS_FUZZ_ENTRY names its function (fuzz_targets.h).
#include <cstddef>
#include <cstdint>

#include "tests/fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return pulsevs::fuzz::PULSEVS_FUZZ_ENTRY(data, size);
}
