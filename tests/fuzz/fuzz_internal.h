#pragma once
// Internal to the fuzz targets: the per-process scratch folders and the input writer.
#include <cstddef>
#include <cstdint>
#include <filesystem>

#include "core/error.h"

namespace pulsevs::fuzz::internal {

// Folders made once per process: studies/ beside a copy of assets/scenarios (the shipped
// studies name `../scenarios/<name>.yaml`), and two copies of the paper-dots target (one
// whose target.yaml, one whose plate.obj is the input).
struct Scratch {
  std::filesystem::path root, study, scenario, camera, target_dir, mesh_dir;
  Scratch();
};
const Scratch& Dirs();

void WriteBytes(const std::filesystem::path& p, const std::uint8_t* data, std::size_t size);

// Runs f; an InputError is an expected outcome.
template <typename F>
int Expect(F&& f) {
  try {
    f();
  } catch (const InputError&) {
  }
  return 0;
}

}  // namespace pulsevs::fuzz::internal
