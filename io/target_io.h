#pragma once
// Target assets: assets/targets/<name>/target.yaml with its mesh (Wavefront OBJ, the plate
// in the target frame T, metres) and texture (PNG). The YAML layout:
//   name: paper-dots
//   mesh: plate.obj                    (relative to the YAML's folder)
//   texture: texture.png
//   plate_size: [0.15, 0.15]           (width along x, height along y, m; centred on T's origin)
//   grid: {rows: 0, cols: 0}           (rows × cols of features for grids, else 0 × 0)
//   features:                          (pose features, in the order used for estimation)
//     - {kind: disc, p: [-0.05, -0.05, 0.0], radius: 0.009}
//     - {kind: corner, p: [...]}       (checkerboard inner corners: no radius)
//   markers:                           (disambiguation marks, not pose features; optional)
//     - {kind: disc, p: [0.0, -0.05, 0.0], radius: 0.004, role: orientation}
//   first_square: black                (checkerboards: the colour of the square diagonally
//                                       beyond features[0] on its (−,−) side; the squares
//                                       alternate from it; optional: colours unknown)
//   symmetry: [0]                      (the plate's rotations about z, degrees, identity
//                                       included, that map its features and markers onto
//                                       themselves: 0, 90, 180, 270; optional, checked
//                                       against the layout, PlanarTarget::symmetries)
//   texture_size: [4096, 4096]         (checked against the PNG)
//   lod_bias: 0.5                      (render hint: texture LOD bias, mip levels; default 1)
//   print: discs                       (render hint: texture (default) samples the texture;
//                                       discs shades the disc features and markers
//                                       analytically, ink_gray on paper_gray, and the
//                                       texture is not decoded; every mark must be a disc)
//   ink_gray: 0, paper_gray: 255       (print: discs only; defaults 0 and 255)
//   description: ...                   (optional)
// Points lie in z = 0 and inside the plate, which the mesh must cover exactly (checked).
#include <optional>
#include <string>

#include "core/enum_names.h"
#include "core/target.h"

namespace pulsevs::io {

enum class TargetPrint { kTexture, kDiscs };
// "texture", "discs"; nullopt for anything else.
constexpr auto EnumNames(TargetPrint) {
  return std::to_array<EnumName<TargetPrint>>(
      {{TargetPrint::kTexture, "texture"}, {TargetPrint::kDiscs, "discs"}});
}

struct TargetAsset {
  PlanarTarget target;
  std::string dir;  // folder of target.yaml
  std::string yaml_path;
  std::string mesh_path;  // absolute or relative to the working directory
  std::string texture_path;
  // The files' bytes, each read once here and checked: the OBJ text and the PNG.
  std::string mesh_obj;
  std::string texture_png;
  int texture_width = 0, texture_height = 0;
  // Texture level-of-detail bias to render this print with (mip levels; `lod_bias` key,
  // default 1): disc prints want 0.5, checker corners 1 (band-limited edges).
  double lod_bias = 1.0;
  // How the renderer draws the print (`print` key): the texture, or the discs shaded
  // analytically in ink_gray on paper_gray.
  TargetPrint print = TargetPrint::kTexture;
  int ink_gray = 0, paper_gray = 255;
  std::string description;
};

// The assets root: $PULSEVS_ASSETS if set and non-empty, else SetAssetsRoot's, else, in a
// program built against an installed pulsevs, the install's share/pulsevs/assets
// (io/assets_dir.cc), else the source tree's assets/ (compile definition PULSEVS_ASSETS_DIR).
std::string AssetsRoot();
// Sets the root AssetsRoot gives when $PULSEVS_ASSETS is not set, over the built-in one (the
// installed Python module: the assets installed beside it). Empty: the built-in one again.
void SetAssetsRoot(const std::string& dir);

// `name_or_dir`: a target name under <assets_root>/targets, a folder holding target.yaml,
// or the path of a target YAML file. `assets_root` empty means AssetsRoot(). Throws
// InputError (file, key, value) for a missing file, malformed YAML, bad values, a missing or
// unreadable texture, a zero texture size, or feature points that are not on the mesh
// (z ≠ 0 or off the plate).
TargetAsset LoadTarget(const std::string& name_or_dir, const std::string& assets_root = "");

}  // namespace pulsevs::io
