#include "io/target_io.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <mutex>
#include <sstream>

#include "core/error.h"
#include "io/file.h"
#include "io/png_io.h"

// Defined by io/assets_dir.cc in a program built against an installed pulsevs; absent (null)
// in the build tree.
extern "C" const char* pulsevs_installed_assets_dir() __attribute__((weak));
#include "io/text.h"
#include "io/yaml_util.h"

#ifndef PULSEVS_ASSETS_DIR
#define PULSEVS_ASSETS_DIR "assets"
#endif

namespace pulsevs::io {
namespace {

namespace fs = std::filesystem;

constexpr double kPlaneTol = 1e-9;  // m: "z = 0" and "on the plate"

struct Box {
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin;
  double ymin = xmin, ymax = -xmin;
  int vertices = 0;
};

// The first `count` numbers of an OBJ record, all finite; throws naming the line otherwise.
std::vector<double> ObjNumbers(const std::string& rest, int count, const std::string& where,
                               const char* expected) {
  std::istringstream ls(rest);
  std::vector<double> v(count);
  for (double& x : v) {
    if (!(ls >> x) || !std::isfinite(x)) {
      throw InputError(where + ": malformed record, expected '" + expected +
                       "' with finite numbers");
    }
  }
  return v;
}

// Twice the signed area in the plate plane of the face's first triangle; throws for a
// vertex index out of range. OBJ indices are 1-based, negative ones count from the end.
double FaceArea2(const std::string& rest, const std::vector<Eigen::Vector2d>& xy,
                 const std::string& where) {
  std::istringstream ls(rest);
  std::string token;
  std::vector<Eigen::Vector2d> corners;
  while (ls >> token) {
    long i = 0;
    try {
      i = std::stol(token.substr(0, token.find('/')));
    } catch (const std::exception&) {
      throw InputError(where + ": malformed face vertex '" + token + "'");
    }
    const long n = static_cast<long>(xy.size());
    const long k = i > 0 ? i - 1 : n + i;
    if (i == 0 || k < 0 || k >= n) {
      throw InputError(where + ": face vertex " + token + " refers to no vertex (" +
                       std::to_string(n) + " so far)");
    }
    corners.push_back(xy[k]);
  }
  if (corners.size() < 3) throw InputError(where + ": a face needs at least 3 vertices");
  const Eigen::Vector2d a = corners[1] - corners[0], b = corners[2] - corners[0];
  return a.x() * b.y() - a.y() * b.x();
}

// The bounding box of an OBJ's vertices. Throws unless every vertex lies in z = 0, every
// number is finite, every face refers to existing vertices and some face has an area.
Box ObjPlaneBox(const std::string& obj_text, const std::string& path) {
  if (const std::string p = MeshSizeProblem(obj_text, path); !p.empty()) throw InputError(p);
  std::istringstream in(obj_text);
  Box b;
  std::vector<Eigen::Vector2d> xy;
  double largest_area2 = 0.0;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const std::string where = path + ":" + std::to_string(lineno);
    const std::size_t sp = line.find_first_of(" \t");
    const std::string tag = line.substr(0, sp);
    const std::string rest = sp == std::string::npos ? "" : line.substr(sp);
    if (tag == "vt") {
      ObjNumbers(rest, 2, where, "vt u v");
    } else if (tag == "f") {
      largest_area2 = std::max(largest_area2, std::abs(FaceArea2(rest, xy, where)));
    } else if (tag == "v") {
      const std::vector<double> p = ObjNumbers(rest, 3, where, "v x y z");
      if (std::abs(p[2]) > kPlaneTol) {
        throw InputError(where + ": vertex z = " + Num(p[2]) +
                         ", expected a planar target mesh in z = 0");
      }
      b.xmin = std::min(b.xmin, p[0]);
      b.xmax = std::max(b.xmax, p[0]);
      b.ymin = std::min(b.ymin, p[1]);
      b.ymax = std::max(b.ymax, p[1]);
      xy.emplace_back(p[0], p[1]);
      ++b.vertices;
    }
  }
  if (b.vertices < 3) throw InputError(path + ": the target mesh has no vertices");
  if (!(largest_area2 > 1e-12)) {
    throw InputError(path + ": the target mesh has no triangle of non-zero area");
  }
  return b;
}

TargetFeature ReadFeature(const YamlMap& m, const std::string& key, std::string* role) {
  TargetFeature f;
  const std::string kind = m.GetString("kind");
  if (kind == "disc") {
    f.kind = FeatureKind::kDisc;
    f.radius_m = m.GetDouble("radius");
    if (!(f.radius_m > 0.0))
      m.Fail("radius", "expected a positive disc radius, got " + Num(f.radius_m));
  } else if (kind == "corner") {
    f.kind = FeatureKind::kCorner;
  } else {
    m.Fail("kind", "expected disc or corner, got '" + kind + "'");
  }
  const std::vector<double> p = m.GetDoubles("p");
  if (p.size() != 3)
    m.Fail("p", "expected [x, y, z] in metres, got " + std::to_string(p.size()) + " values");
  f.p_TF_T = Eigen::Vector3d(p[0], p[1], p[2]);
  if (std::abs(p[2]) > kPlaneTol) {
    m.Fail("p", "z = " + Num(p[2]) + ": feature points must lie on the target plane z = 0");
  }
  if (role != nullptr) {
    *role = m.GetString("role", "");
    if (!role->empty() && *role != "orientation") {
      m.Fail("role", "expected orientation (or no role), got '" + *role + "'");
    }
  }
  m.CheckNoUnknownKeys();
  (void)key;
  return f;
}

}  // namespace

namespace {

std::mutex g_assets_mutex;
std::string g_assets_root;  // SetAssetsRoot's

}  // namespace

void SetAssetsRoot(const std::string& dir) {
  const std::lock_guard<std::mutex> lock(g_assets_mutex);
  g_assets_root = dir;
}

std::string AssetsRoot() {
  const char* env = std::getenv("PULSEVS_ASSETS");
  if (env != nullptr && env[0] != '\0') return env;
  {
    const std::lock_guard<std::mutex> lock(g_assets_mutex);
    if (!g_assets_root.empty()) return g_assets_root;
  }
  // A program built against an installed pulsevs defines it (io/assets_dir.cc).
  if (pulsevs_installed_assets_dir != nullptr) return pulsevs_installed_assets_dir();
  return PULSEVS_ASSETS_DIR;
}

namespace {

// The target.yaml that a name (under ASSETS/targets), a folder or a YAML path designates.
fs::path FindTargetYaml(const std::string& name_or_dir, const std::string& assets_root) {
  if (name_or_dir.empty()) throw InputError("target: expected a target name or folder, got ''");
  const fs::path given(name_or_dir);
  if (given.extension() == ".yaml" || given.extension() == ".yml") return given;
  if (name_or_dir.find('/') != std::string::npos || fs::is_directory(given)) {
    return given / "target.yaml";
  }
  const fs::path root(assets_root.empty() ? AssetsRoot() : assets_root);
  const fs::path yaml = root / "targets" / name_or_dir / "target.yaml";
  if (!fs::is_regular_file(yaml)) {
    std::string known;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(root / "targets", ec)) {
      if (fs::is_regular_file(e.path() / "target.yaml")) {
        known += (known.empty() ? "" : ", ") + e.path().filename().string();
      }
    }
    throw InputError("target '" + name_or_dir + "': no " + yaml.string() +
                     " (known targets: " + (known.empty() ? "none" : known) + ")");
  }
  return yaml;
}

// How the print looks: description, LOD bias, print kind, ink and paper grays.
void ReadPrintLook(const YamlMap& root, TargetAsset* a) {
  a->description = root.GetString("description", "");
  a->lod_bias = root.GetDouble("lod_bias", 1.0);
  if (std::abs(a->lod_bias) > 4.0) {
    root.Fail("lod_bias", "expected a texture LOD bias in [-4, 4] mip levels, got " +
                              std::to_string(a->lod_bias));
  }
  if (root.Has("print")) {
    const std::string print = root.GetString("print");
    const std::optional<TargetPrint> p = ParseEnum<TargetPrint>(print);
    if (!p) root.Fail("print", "expected texture or discs, got '" + print + "'");
    a->print = *p;
  }
  a->ink_gray = root.GetInt("ink_gray", 0);
  a->paper_gray = root.GetInt("paper_gray", 255);
  if (a->ink_gray < 0 || a->paper_gray > 255 || a->ink_gray >= a->paper_gray) {
    root.Fail("ink_gray", "expected 0 <= ink_gray < paper_gray <= 255, got ink_gray " +
                              std::to_string(a->ink_gray) + " paper_gray " +
                              std::to_string(a->paper_gray));
  }
}

// The mesh and texture paths (relative to the YAML's folder) and the plate's size.
void ReadPlate(const YamlMap& root, const fs::path& dir, TargetAsset* a) {
  a->mesh_path = (dir / root.GetString("mesh")).string();
  a->texture_path = (dir / root.GetString("texture")).string();
  const std::vector<double> plate = root.GetDoubles("plate_size");
  if (plate.size() != 2 || !(plate[0] > 0.0) || !(plate[1] > 0.0)) {
    root.Fail("plate_size", "expected [width, height] in metres, both positive");
  }
  a->target.plate_width_m = plate[0];
  a->target.plate_height_m = plate[1];
}

// The optional grid, the features (as many as the grid's cells, if there is a grid) and the
// optional markers.
void ReadMarks(const YamlMap& root, PlanarTarget* t) {
  if (root.Has("grid")) {
    const YamlMap g = root.GetMap("grid");
    t->grid_rows = g.GetInt("rows");
    t->grid_cols = g.GetInt("cols");
    g.CheckNoUnknownKeys();
    if (t->grid_rows < 0 || t->grid_cols < 0 || t->grid_rows > 1000 || t->grid_cols > 1000) {
      root.Fail("grid", "expected rows and cols in [0, 1000], got " + std::to_string(t->grid_rows) +
                            " x " + std::to_string(t->grid_cols));
    }
  }
  const std::vector<YamlMap> features = root.GetMaps("features");
  if (features.empty()) root.Fail("features", "expected at least one feature");
  for (const YamlMap& f : features) t->features.push_back(ReadFeature(f, "features", nullptr));
  if (t->grid_rows * t->grid_cols != 0 &&
      t->grid_rows * t->grid_cols != static_cast<int>(t->features.size())) {
    root.Fail("grid", "rows × cols = " + std::to_string(t->grid_rows * t->grid_cols) +
                          " but there are " + std::to_string(t->features.size()) + " features");
  }
  if (root.Has("markers")) {
    for (const YamlMap& f : root.GetMaps("markers")) {
      std::string role;
      t->markers.push_back(ReadFeature(f, "markers", &role));
    }
  }
  if (root.Has("first_square")) {
    const std::string c = root.GetString("first_square");
    if (c != "black" && c != "white") {
      root.Fail("first_square", "expected black or white, got '" + c + "'");
    }
    if (t->grid_rows * t->grid_cols == 0 || t->features[0].kind != FeatureKind::kCorner) {
      root.Fail("first_square",
                "the colour of a checkerboard's first square: expected a grid of "
                "corner features");
    }
    t->first_square = c == "black" ? 1 : -1;
  }
}

// "[0, 180]": the identity and the symmetries' angles, degrees.
std::string AnglesText(const std::vector<double>& deg) {
  std::string s = "[";
  for (std::size_t i = 0; i < deg.size(); ++i) s += (i ? ", " : "") + Num(deg[i]);
  return s + "]";
}

// The target's symmetries from its layout; the optional `symmetry` key (degrees, the
// identity included) must state the same.
void FindAndCheckSymmetry(const YamlMap& root, PlanarTarget* t) {
  t->symmetries = FindSymmetries(*t);
  if (!root.Has("symmetry")) return;
  std::vector<double> found = {0.0};
  for (const TargetSymmetry& s : t->symmetries) found.push_back(s.angle_deg);
  std::vector<double> stated = root.GetDoubles("symmetry");
  if (stated.size() > 4) {
    root.Fail("symmetry", "expected at most 4 angles (0, 90, 180, 270 degrees), got " +
                              std::to_string(stated.size()));
  }
  std::sort(stated.begin(), stated.end());
  if (stated != found) {
    root.Fail("symmetry",
              "the plate's rotations about z that map its features and markers onto "
              "themselves are " +
                  AnglesText(found) + " degrees, but the file states " + AnglesText(stated));
  }
}

// print: discs needs every mark of `list` (under `key`) to be a disc.
void CheckAllDiscs(const YamlMap& root, const std::vector<TargetFeature>& list, const char* key) {
  for (size_t i = 0; i < list.size(); ++i) {
    if (list[i].kind != FeatureKind::kDisc) {
      root.Fail("print", std::string("print: discs needs every mark to be a disc, but ") + key +
                             "[" + std::to_string(i) + "] is a corner");
    }
  }
}

// The fields of target.yaml; `tex_size` gets the optional texture_size.
TargetAsset ReadTargetYaml(const fs::path& yaml, std::vector<int>* tex_size) {
  TargetAsset a;
  a.yaml_path = yaml.string();
  a.dir = yaml.parent_path().string();
  const YamlMap root = YamlMap::LoadFile(a.yaml_path);
  PlanarTarget& t = a.target;
  t.name = root.GetString("name");
  ReadPrintLook(root, &a);
  ReadPlate(root, yaml.parent_path(), &a);
  ReadMarks(root, &t);
  FindAndCheckSymmetry(root, &t);
  if (root.Has("texture_size")) {
    for (double v : root.GetDoubles("texture_size")) tex_size->push_back(static_cast<int>(v));
  }
  root.CheckNoUnknownKeys();
  if (a.print == TargetPrint::kDiscs) {
    CheckAllDiscs(root, t.features, "features");
    CheckAllDiscs(root, t.markers, "markers");
  }
  if (fs::path(a.mesh_path).extension() != ".obj") {
    root.Fail("mesh", "expected a Wavefront .obj file, got '" + a.mesh_path + "'");
  }
  return a;
}

// The mesh must be the plate: planar in z = 0, covering exactly plate_size, centred; every
// feature (disc by its radius) must lie on it.
void CheckMeshIsThePlate(const TargetAsset& a) {
  const PlanarTarget& t = a.target;
  const Box b = ObjPlaneBox(a.mesh_obj, a.mesh_path);
  const double hw = 0.5 * t.plate_width_m, hh = 0.5 * t.plate_height_m;
  if (std::abs(b.xmin + hw) > kPlaneTol || std::abs(b.xmax - hw) > kPlaneTol ||
      std::abs(b.ymin + hh) > kPlaneTol || std::abs(b.ymax - hh) > kPlaneTol) {
    throw InputError(a.mesh_path + ": mesh spans x [" + Num(b.xmin) + ", " + Num(b.xmax) + "] y [" +
                     Num(b.ymin) + ", " + Num(b.ymax) + "] but " + a.yaml_path + " plate_size is " +
                     Num(t.plate_width_m) + " x " + Num(t.plate_height_m) +
                     " centred on the origin");
  }
  auto check_on_plate = [&](const std::vector<TargetFeature>& list, const char* key) {
    for (size_t i = 0; i < list.size(); ++i) {
      const TargetFeature& f = list[i];
      const double r = f.kind == FeatureKind::kDisc ? f.radius_m : 0.0;
      if (std::abs(f.p_TF_T.x()) + r > hw + kPlaneTol ||
          std::abs(f.p_TF_T.y()) + r > hh + kPlaneTol) {
        throw InputError(a.yaml_path + ": " + key + "[" + std::to_string(i) + "] at (" +
                         Num(f.p_TF_T.x()) + ", " + Num(f.p_TF_T.y()) + ") radius " + Num(r) +
                         " is not on the mesh (plate " + Num(t.plate_width_m) + " x " +
                         Num(t.plate_height_m) + " m)");
      }
    }
  };
  check_on_plate(t.features, "features");
  check_on_plate(t.markers, "markers");
}

// The texture must be a PNG of non-zero size, matching texture_size when given.
void ReadTextureSize(const std::vector<int>& tex_size, TargetAsset* a) {
  if (const std::string why = NotARegularFile(a->texture_path); !why.empty()) {
    throw InputError(a->yaml_path + ": texture: '" + a->texture_path + "' " + why);
  }
  a->texture_png = ReadRegularFile(a->texture_path);
  const PngSize s = PngSizeOf(a->texture_png, a->texture_path);
  if (s.width <= 0 || s.height <= 0) {
    throw InputError(a->texture_path + ": texture has a zero image size");
  }
  if (!tex_size.empty() &&
      (tex_size.size() != 2 || tex_size[0] != s.width || tex_size[1] != s.height)) {
    throw InputError(a->yaml_path + ": texture_size does not match " + a->texture_path + " (" +
                     std::to_string(s.width) + "x" + std::to_string(s.height) + ")");
  }
  a->texture_width = s.width;
  a->texture_height = s.height;
}

}  // namespace

TargetAsset LoadTarget(const std::string& name_or_dir, const std::string& assets_root) {
  std::vector<int> tex_size;
  TargetAsset a = ReadTargetYaml(FindTargetYaml(name_or_dir, assets_root), &tex_size);
  a.mesh_obj = ReadRegularFile(a.mesh_path);
  CheckMeshIsThePlate(a);
  ReadTextureSize(tex_size, &a);
  return a;
}

}  // namespace pulsevs::io
