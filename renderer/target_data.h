#pragma once
// Internal to the renderer: the CPU-side target mesh, loaded with assimp.
#include <cstdint>
#include <string>
#include <vector>

namespace pulsevs::renderer::internal {

struct MeshData {
  // Triangles, 3 vertices each, interleaved x, y, z (target frame, m), s, t (texture
  // coordinates, t = 0 on the texture's first (top) row).
  std::vector<float> vertices;
  int vertex_count = 0;
};

// Throws InputError naming the file on any failure.
MeshData LoadMesh(const std::string& path);

}  // namespace pulsevs::renderer::internal
