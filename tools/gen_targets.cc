// pulsevs_gen_targets: writes the shipped target assets (mesh, texture, target.yaml) from
// one description each, so that geometry, texture and feature points agree by construction.
//
//   pulsevs_gen_targets OUT_ROOT [NAME...]   → OUT_ROOT/<name>/{target.yaml,plate.obj,texture.png}
//
// The plate is a quad in z = 0 of the target frame T, centred on the origin; the texture
// covers it exactly (texel (i, j) spans x ∈ [−W/2 + i W/N, −W/2 + (i+1) W/N], row j = 0 at
// y = −H/2, the top of the printed face as seen at X_CT = (I, (0, 0, D))). Ink is 0, paper
// 255; every texel holds the exact area coverage of the ink (anti-aliased edges).
//
// Texel alignment (checked here): the texture sides are multiples of 2^kAlignedLevels and
// every feature point (disc centre, checker corner, square edge) falls on a texel corner of
// mip level kAlignedLevels. Then each mip level (2x2 box filter) is exactly point-symmetric
// about every feature, and so is its bilinear reconstruction: the renderer's trilinear
// sampling places the features without the sub-texel phase error (up to ~0.1 px on edges
// and corners) that a misaligned texture shows.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/image.h"
#include "core/target.h"
#include "io/file.h"
#include "io/png_io.h"
#include "io/text.h"
#include "io/yaml_util.h"

namespace {

struct Disc {
  double x, y, r;
};
struct Rect {  // axis-aligned ink rectangle
  double x0, y0, x1, y1;
};

struct Spec {
  std::string name, description;
  double lod_bias = 1.0;    // render hint written to target.yaml
  bool disc_print = false;  // print: discs (analytic shading) in target.yaml
  double plate_w, plate_h;
  int tex_w, tex_h;
  std::vector<Disc> features;  // disc features (empty for checkerboards)
  std::vector<Disc> markers;
  std::vector<Rect> squares;                       // checkerboard ink
  std::vector<std::pair<double, double>> corners;  // checkerboard inner corners
  int rows = 0, cols = 0;
  std::string first_square;          // checkerboards: "black" (ink) or "white"
  std::vector<int> symmetry_deg{0};  // stated; checked against the layout (CheckSymmetry)
};

// Area fraction of the texel [x0,x1]x[y0,y1] covered by the disc (integrated over 64 rows,
// exact chord length in each).
double DiscCoverage(const Disc& d, double x0, double x1, double y0, double y1) {
  const double nx = std::clamp(d.x, x0, x1), ny = std::clamp(d.y, y0, y1);
  if (std::hypot(nx - d.x, ny - d.y) >= d.r) return 0.0;
  const double fx = std::max(std::abs(x0 - d.x), std::abs(x1 - d.x));
  const double fy = std::max(std::abs(y0 - d.y), std::abs(y1 - d.y));
  if (std::hypot(fx, fy) <= d.r) return 1.0;
  constexpr int kRows = 64;
  double sum = 0.0;
  for (int k = 0; k < kRows; ++k) {
    const double y = y0 + (k + 0.5) * (y1 - y0) / kRows;
    const double dy = y - d.y;
    if (std::abs(dy) >= d.r) continue;
    const double h = std::sqrt(d.r * d.r - dy * dy);
    sum += std::max(0.0, std::min(x1, d.x + h) - std::max(x0, d.x - h));
  }
  return sum / (kRows * (x1 - x0));
}

double RectCoverage(const Rect& r, double x0, double x1, double y0, double y1) {
  const double w = std::max(0.0, std::min(x1, r.x1) - std::max(x0, r.x0));
  const double h = std::max(0.0, std::min(y1, r.y1) - std::max(y0, r.y0));
  return w * h / ((x1 - x0) * (y1 - y0));
}

constexpr int kAlignedLevels = 8;

// Throws unless the features sit on texel corners of level kAlignedLevels (see top).
void CheckAlignment(const Spec& s) {
  const int step = 1 << kAlignedLevels;
  auto on_grid = [&](double v, double extent, int texels) {
    const double t = (v + 0.5 * extent) / extent * texels / step;
    return std::abs(t - std::round(t)) < 1e-9;
  };
  std::string bad;
  if (s.tex_w % step != 0 || s.tex_h % step != 0) bad = "texture size";
  for (const Disc& d : s.features) {
    if (!on_grid(d.x, s.plate_w, s.tex_w) || !on_grid(d.y, s.plate_h, s.tex_h)) bad = "disc";
  }
  for (const Disc& d : s.markers) {
    if (!on_grid(d.x, s.plate_w, s.tex_w) || !on_grid(d.y, s.plate_h, s.tex_h)) bad = "marker";
  }
  for (const Rect& r : s.squares) {
    if (!on_grid(r.x0, s.plate_w, s.tex_w) || !on_grid(r.x1, s.plate_w, s.tex_w) ||
        !on_grid(r.y0, s.plate_h, s.tex_h) || !on_grid(r.y1, s.plate_h, s.tex_h)) {
      bad = "square";
    }
  }
  if (!bad.empty()) {
    throw pulsevs::InputError(s.name + ": a " + bad +
                              " is not aligned to the texel grid of mip level " +
                              std::to_string(kAlignedLevels));
  }
}

// Throws unless the stated symmetry is the layout's (pulsevs::FindSymmetries, as the loader
// finds it).
void CheckSymmetry(const Spec& s) {
  pulsevs::PlanarTarget t;
  t.plate_width_m = s.plate_w;
  t.plate_height_m = s.plate_h;
  t.grid_rows = s.rows;
  t.grid_cols = s.cols;
  t.first_square = s.first_square == "black" ? 1 : s.first_square == "white" ? -1 : 0;
  for (const Disc& d : s.features) {
    t.features.push_back({Eigen::Vector3d(d.x, d.y, 0), pulsevs::FeatureKind::kDisc, d.r});
  }
  for (const auto& c : s.corners) {
    t.features.push_back({Eigen::Vector3d(c.first, c.second, 0), pulsevs::FeatureKind::kCorner, 0});
  }
  for (const Disc& d : s.markers) {
    t.markers.push_back({Eigen::Vector3d(d.x, d.y, 0), pulsevs::FeatureKind::kDisc, d.r});
  }
  std::vector<int> found{0};
  for (const pulsevs::TargetSymmetry& sym : pulsevs::FindSymmetries(t)) {
    found.push_back(sym.angle_deg);
  }
  if (found != s.symmetry_deg) {
    throw pulsevs::InputError(s.name + ": the stated symmetry does not match the layout's (" +
                              std::to_string(found.size()) + " rotations)");
  }
}

pulsevs::Image8 Texture(const Spec& s) {
  pulsevs::Image8 img;
  img.Resize(s.tex_w, s.tex_h, 1);
  std::fill(img.data.begin(), img.data.end(), 255);
  const double tx = s.plate_w / s.tex_w, ty = s.plate_h / s.tex_h;
  auto to_col = [&](double x) { return (x + 0.5 * s.plate_w) / tx; };
  auto to_row = [&](double y) { return (y + 0.5 * s.plate_h) / ty; };
  // Ink shapes do not overlap, so coverages add.
  std::vector<double> cover(img.data.size(), 0.0);
  auto paint = [&](double xa, double xb, double ya, double yb, auto coverage) {
    const int i0 = std::max(0, static_cast<int>(std::floor(to_col(xa))) - 1);
    const int i1 = std::min(s.tex_w - 1, static_cast<int>(std::ceil(to_col(xb))) + 1);
    const int j0 = std::max(0, static_cast<int>(std::floor(to_row(ya))) - 1);
    const int j1 = std::min(s.tex_h - 1, static_cast<int>(std::ceil(to_row(yb))) + 1);
    for (int j = j0; j <= j1; ++j) {
      const double y0 = -0.5 * s.plate_h + j * ty, y1 = y0 + ty;
      for (int i = i0; i <= i1; ++i) {
        const double x0 = -0.5 * s.plate_w + i * tx, x1 = x0 + tx;
        cover[static_cast<size_t>(j) * s.tex_w + i] += coverage(x0, x1, y0, y1);
      }
    }
  };
  std::vector<Disc> discs = s.features;
  discs.insert(discs.end(), s.markers.begin(), s.markers.end());
  for (const Disc& d : discs) {
    paint(d.x - d.r, d.x + d.r, d.y - d.r, d.y + d.r,
          [&](double x0, double x1, double y0, double y1) {
            return DiscCoverage(d, x0, x1, y0, y1);
          });
  }
  for (const Rect& r : s.squares) {
    paint(r.x0, r.x1, r.y0, r.y1, [&](double x0, double x1, double y0, double y1) {
      return RectCoverage(r, x0, x1, y0, y1);
    });
  }
  for (size_t k = 0; k < cover.size(); ++k) {
    const double c = std::clamp(cover[k], 0.0, 1.0);
    img.data[k] = static_cast<std::uint8_t>(std::lround(255.0 * (1.0 - c)));
  }
  return img;
}

std::string Obj(const Spec& s) {
  const double hw = 0.5 * s.plate_w, hh = 0.5 * s.plate_h;
  std::string o = "# " + s.name + " plate, generated by pulsevs_gen_targets (do not edit).\n";
  o += "# Target frame T, metres; printed face towards -z; vt: OBJ convention (v = 1 at the\n";
  o += "# texture's top row, which is at y = -H/2).\n";
  o += "o plate\n";
  o += "v " + pulsevs::io::Num(-hw) + " " + pulsevs::io::Num(-hh) + " 0\n";
  o += "v " + pulsevs::io::Num(hw) + " " + pulsevs::io::Num(-hh) + " 0\n";
  o += "v " + pulsevs::io::Num(hw) + " " + pulsevs::io::Num(hh) + " 0\n";
  o += "v " + pulsevs::io::Num(-hw) + " " + pulsevs::io::Num(hh) + " 0\n";
  o += "vt 0 1\nvt 1 1\nvt 1 0\nvt 0 0\n";
  o += "vn 0 0 -1\n";
  o += "f 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n";
  return o;
}

std::string Yaml(const Spec& s) {
  std::string y = "# Generated by pulsevs_gen_targets (tools/gen_targets.cc); do not edit.\n";
  y += "# Target frame T: features in z = 0, centred on the origin, printed face seen from\n";
  y += "# -z; X_CT = (I, (0, 0, D)) is the fronto-parallel view. Ink gray 0, paper 255.\n";
  y += "name: " + s.name + "\n";
  y += "description: \"" + s.description + "\"\n";
  y += "mesh: plate.obj\ntexture: texture.png\n";
  y += "texture_size: [" + std::to_string(s.tex_w) + ", " + std::to_string(s.tex_h) + "]\n";
  y += "lod_bias: " + pulsevs::io::Num(s.lod_bias) + "\n";
  if (s.disc_print) y += "print: discs\n";
  y += "plate_size: [" + pulsevs::io::Num(s.plate_w) + ", " + pulsevs::io::Num(s.plate_h) + "]\n";
  y += "grid: {rows: " + std::to_string(s.rows) + ", cols: " + std::to_string(s.cols) + "}\n";
  if (!s.first_square.empty()) y += "first_square: " + s.first_square + "\n";
  y += "symmetry: [";
  for (size_t i = 0; i < s.symmetry_deg.size(); ++i) {
    y += (i ? ", " : "") + std::to_string(s.symmetry_deg[i]);
  }
  y += "]\n";
  y += "features:\n";
  for (const Disc& d : s.features) {
    y += "  - {kind: disc, p: [" + pulsevs::io::Num(d.x) + ", " + pulsevs::io::Num(d.y) +
         ", 0], radius: " + pulsevs::io::Num(d.r) + "}\n";
  }
  for (const auto& c : s.corners) {
    y += "  - {kind: corner, p: [" + pulsevs::io::Num(c.first) + ", " + pulsevs::io::Num(c.second) +
         ", 0]}\n";
  }
  if (!s.markers.empty()) {
    y += "markers:\n";
    for (const Disc& d : s.markers) {
      y += "  - {kind: disc, p: [" + pulsevs::io::Num(d.x) + ", " + pulsevs::io::Num(d.y) +
           ", 0], radius: " + pulsevs::io::Num(d.r) + ", role: orientation}\n";
    }
  }
  return y;
}

// The paper scenario's square of side 0.1 m, discs ordered as
// PlanarTarget::PaperSquare: (−,−), (+,−), (+,+), (−,+). The orientation dot sits on the
// midpoint of the (−,−)–(+,−) edge, breaking the square's 4-fold rotational symmetry
// (φ_Z reaches 180°), and is 2.25x smaller than the pose discs.
Spec PaperDots() {
  Spec s;
  s.name = "paper-dots";
  s.description =
      "4 discs (radius 9 mm) at the corners of the paper's 0.1 m square, plus an "
      "orientation dot (radius 4 mm) at (0, -0.05), on a 0.15 m white plate";
  s.plate_w = s.plate_h = 0.15;
  s.tex_w = s.tex_h = 3072;  // 0.025 m = 512 texels
  const double h = 0.05, r = 0.009;
  s.features = {{-h, -h, r}, {h, -h, r}, {h, h, r}, {-h, h, r}};
  s.markers = {{0.0, -h, 0.004}};
  s.lod_bias = 0.5;     // pose bias 0.009 mm on noise-free renders, against 0.023 mm at 1
  s.disc_print = true;  // analytic shading: faster, no texture decode, sharper edges
  return s;
}

// 7 x 5 discs on a 25 mm pitch, row-major from (−,−).
Spec CircleGrid() {
  Spec s;
  s.name = "circle-grid";
  s.description = "7 x 5 discs (radius 6 mm) on a 25 mm pitch, row-major from (-,-)";
  s.rows = 5;
  s.cols = 7;
  const double pitch = 0.025, r = 0.006;
  s.plate_w = 0.2;
  s.plate_h = 0.15;
  s.tex_w = 4096;  // pitch 0.025 m = 512 texels
  s.tex_h = 3072;
  for (int j = 0; j < s.rows; ++j) {
    for (int i = 0; i < s.cols; ++i) {
      s.features.push_back({(i - 0.5 * (s.cols - 1)) * pitch, (j - 0.5 * (s.rows - 1)) * pitch, r});
    }
  }
  s.lod_bias = 0.5;
  s.disc_print = true;
  s.symmetry_deg = {0, 180};
  return s;
}

// The circle grid with an orientation disc (radius 3 mm, half the discs') halfway between
// the first two discs of the first row, at (−0.0625, −0.05): the 35 pose discs stay the full
// grid, and the half-turn that maps the grid onto itself moves the marker where there is none.
Spec CircleGridMarked() {
  Spec s = CircleGrid();
  s.name = "circle-grid-marked";
  s.description =
      "7 x 5 discs (radius 6 mm) on a 25 mm pitch, row-major from (-,-), plus an orientation "
      "disc (radius 3 mm) at (-0.0625, -0.05) between the first two";
  s.markers = {{-0.0625, -0.05, 0.003}};
  s.symmetry_deg = {0};
  return s;
}

// Squares of `sq` (black where column + row is even: black top-left) on (cols + 1) x (rows +
// 1) and the inner corners, row-major from (−,−).
void CheckerSquares(double sq, Spec* s) {
  const int nx = s->cols + 1, ny = s->rows + 1;
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      if ((i + j) % 2 != 0) continue;
      const double x0 = (i - 0.5 * nx) * sq, y0 = (j - 0.5 * ny) * sq;
      s->squares.push_back({x0, y0, x0 + sq, y0 + sq});
    }
  }
  for (int j = 0; j < s->rows; ++j) {
    for (int i = 0; i < s->cols; ++i) {
      s->corners.push_back({(i - 0.5 * (s->cols - 1)) * sq, (j - 0.5 * (s->rows - 1)) * sq});
    }
  }
  s->first_square = "black";
}

// 8 x 6 inner corners of 9 x 7 squares of 20 mm, black top-left, row-major from (−,−).
Spec Checkerboard() {
  Spec s;
  s.name = "checkerboard";
  s.description =
      "8 x 6 inner corners (9 x 7 squares of 20 mm, black top-left), row-major from (-,-)";
  s.rows = 6;
  s.cols = 8;
  const double sq = 0.02;
  s.plate_w = 0.22;
  s.plate_h = 0.18;
  s.tex_w = 2816;  // square 0.02 m = 256 texels
  s.tex_h = 2304;
  CheckerSquares(sq, &s);
  s.symmetry_deg = {0, 180};  // 9 x 7: the half-turn keeps every square's colour
  return s;
}

// 8 x 5 inner corners of 9 x 6 squares of 20 mm, black top-left: odd x even squares, so the
// half-turn that maps the corners onto themselves swaps the colours (the bottom-right square
// is white). The detector reads the colour to order OpenCV's corners.
Spec Checkerboard9x6() {
  Spec s;
  s.name = "checkerboard-9x6";
  s.description =
      "8 x 5 inner corners (9 x 6 squares of 20 mm, black top-left, white bottom-right), "
      "row-major from (-,-)";
  s.rows = 5;
  s.cols = 8;
  s.plate_w = 0.22;
  s.plate_h = 0.16;
  s.tex_w = 2816;  // square 0.02 m = 256 texels
  s.tex_h = 2048;
  CheckerSquares(0.02, &s);
  return s;
}

std::vector<Spec> Specs() {
  return {PaperDots(), CircleGrid(), Checkerboard(), CircleGridMarked(), Checkerboard9x6()};
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: pulsevs_gen_targets OUT_ROOT [NAME...]\n");
    return 2;
  }
  const std::filesystem::path root(argv[1]);
  std::vector<std::string> only(argv + 2, argv + argc);
  try {
    for (const Spec& s : Specs()) {
      if (!only.empty() && std::find(only.begin(), only.end(), s.name) == only.end()) continue;
      CheckAlignment(s);
      CheckSymmetry(s);
      const auto dir = root / s.name;
      std::filesystem::create_directories(dir);
      pulsevs::io::WriteFileAtomic((dir / "target.yaml").string(), Yaml(s));
      pulsevs::io::WriteFileAtomic((dir / "plate.obj").string(), Obj(s));
      pulsevs::io::WritePng((dir / "texture.png").string(), Texture(s));
      std::printf("%s\n", dir.string().c_str());
    }
  } catch (const pulsevs::InputError& e) {
    std::fprintf(stderr, "pulsevs_gen_targets: error: %s\n", e.what());
    return 2;
  }
  return 0;
}
