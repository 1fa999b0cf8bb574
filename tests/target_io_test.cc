// Target assets: the shipped targets load and agree with their texture and generator; bad
// asset files give InputError naming the file.
#include "io/target_io.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include "core/error.h"
#include "io/png_io.h"
#include "tests/test_util.h"

namespace pulsevs::io {
namespace {

namespace fs = std::filesystem;
const std::string kAssets = std::string(PULSEVS_SOURCE_DIR) + "/assets";

using test::ReadFile;

using test::ErrorOf;

TEST(TargetIo, ShippedTargetsLoad) {
  const TargetAsset p = LoadTarget("paper-dots", kAssets);
  EXPECT_EQ(p.target.name, "paper-dots");
  ASSERT_EQ(p.target.features.size(), 4u);
  const PlanarTarget square = PlanarTarget::PaperSquare(0.1);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(p.target.features[i].p_TF_T, square.features[i].p_TF_T) << i;
    EXPECT_EQ(p.target.features[i].kind, FeatureKind::kDisc);
    EXPECT_GE(p.target.features[i].radius_m, 0.008);
  }
  // One orientation mark, not a pose point, smaller than the discs, off the square's centre:
  // it breaks the square's 4-fold rotational symmetry.
  ASSERT_EQ(p.target.markers.size(), 1u);
  EXPECT_LT(p.target.markers[0].radius_m, 0.6 * p.target.features[0].radius_m);
  EXPECT_GT(p.target.markers[0].p_TF_T.norm(), 0.02);
  EXPECT_TRUE(fs::is_regular_file(p.mesh_path));
  EXPECT_TRUE(fs::is_regular_file(p.texture_path));

  const TargetAsset g = LoadTarget("circle-grid", kAssets);
  EXPECT_EQ(g.target.grid_rows, 5);
  EXPECT_EQ(g.target.grid_cols, 7);
  EXPECT_EQ(g.target.features.size(), 35u);
  const TargetAsset c = LoadTarget("checkerboard", kAssets);
  EXPECT_EQ(c.target.grid_rows, 6);
  EXPECT_EQ(c.target.grid_cols, 8);
  ASSERT_EQ(c.target.features.size(), 48u);
  EXPECT_EQ(c.target.features[0].kind, FeatureKind::kCorner);
  // By folder and by YAML path too.
  EXPECT_EQ(LoadTarget(kAssets + "/targets/checkerboard").target.name, "checkerboard");
  EXPECT_EQ(LoadTarget(kAssets + "/targets/checkerboard/target.yaml").target.name, "checkerboard");
}

// The texture's ink centroid around each disc is the feature point: texture and YAML agree.
TEST(TargetIo, TextureDiscsSitOnTheFeaturePoints) {
  for (const char* name : {"paper-dots", "circle-grid"}) {
    const TargetAsset a = LoadTarget(name, kAssets);
    const Image8 tex = ReadPngGray(a.texture_path);
    const double sx = tex.width / a.target.plate_width_m, sy = tex.height / a.target.plate_height_m;
    std::vector<TargetFeature> discs = a.target.features;
    discs.insert(discs.end(), a.target.markers.begin(), a.target.markers.end());
    for (const TargetFeature& f : discs) {
      // Texel (i, j) centre at x = −W/2 + (i + 0.5)/sx.
      const double ci = (f.p_TF_T.x() + 0.5 * a.target.plate_width_m) * sx - 0.5;
      const double cj = (f.p_TF_T.y() + 0.5 * a.target.plate_height_m) * sy - 0.5;
      const double reach = 1.3 * f.radius_m * std::max(sx, sy);
      double sw = 0, si = 0, sj = 0;
      for (int j = static_cast<int>(cj - reach); j <= static_cast<int>(cj + reach); ++j) {
        for (int i = static_cast<int>(ci - reach); i <= static_cast<int>(ci + reach); ++i) {
          const double w = 255.0 - tex.row(j)[i];
          sw += w;
          si += w * i;
          sj += w * j;
        }
      }
      EXPECT_NEAR(si / sw, ci, 0.01) << name;
      EXPECT_NEAR(sj / sw, cj, 0.01) << name;
      // Area of ink = π r².
      EXPECT_NEAR(sw / 255.0 / (sx * sy), M_PI * f.radius_m * f.radius_m,
                  0.002 * M_PI * f.radius_m * f.radius_m)
          << name;
    }
  }
}

// The committed assets are what the generator writes (one description, no hand edits).
TEST(TargetIo, CommittedAssetsMatchTheGenerator) {
  const fs::path out =
      fs::temp_directory_path() / ("pulsevs_gen_targets_test_" + std::to_string(::getpid()));
  fs::remove_all(out);
  const std::string cmd = std::string(PULSEVS_GEN_TARGETS) + " " + out.string() + " > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  for (const char* name :
       {"paper-dots", "circle-grid", "checkerboard", "circle-grid-marked", "checkerboard-9x6"}) {
    const std::string a = kAssets + "/targets/" + name, b = (out / name).string();
    EXPECT_EQ(ReadFile(a + "/target.yaml"), ReadFile(b + "/target.yaml")) << name;
    EXPECT_EQ(ReadFile(a + "/plate.obj"), ReadFile(b + "/plate.obj")) << name;
    EXPECT_EQ(ReadPngGray(a + "/texture.png").data, ReadPngGray(b + "/texture.png").data) << name;
  }
}

std::vector<int> Angles(const std::vector<TargetSymmetry>& symmetries) {
  std::vector<int> a;
  for (const TargetSymmetry& s : symmetries) a.push_back(s.angle_deg);
  return a;
}
std::vector<int> Angles(const PlanarTarget& t) { return Angles(t.symmetries); }

// The symmetry is found from the layout (core/target.h FindSymmetries, by LoadTarget):
// paper-dots none (the orientation dot breaks the square's), the circle grid and the 9 x 7
// checkerboard the half-turn, a square 2 x 2 grid the quarter-turns, the new variants none.
TEST(TargetIo, SymmetryIsFoundFromTheLayout) {
  using V = std::vector<int>;
  EXPECT_EQ(Angles(LoadTarget("paper-dots", kAssets).target), V{});
  EXPECT_EQ(Angles(LoadTarget("checkerboard", kAssets).target), V{180});
  EXPECT_EQ(Angles(LoadTarget("circle-grid-marked", kAssets).target), V{});
  const PlanarTarget board = LoadTarget("checkerboard-9x6", kAssets).target;
  EXPECT_EQ(Angles(board), V{});
  const PlanarTarget grid = LoadTarget("circle-grid", kAssets).target;
  ASSERT_EQ(Angles(grid), V{180});
  // The half-turn: features[map[i]] lies at X_TT' · features[i] = −features[i].
  const TargetSymmetry& half = grid.symmetries[0];
  ASSERT_EQ(half.feature_map.size(), grid.features.size());
  for (std::size_t i = 0; i < grid.features.size(); ++i) {
    const Eigen::Vector3d p = grid.features[i].p_TF_T;
    EXPECT_LT((grid.features[half.feature_map[i]].p_TF_T - half.X_TTs * p).norm(), 1e-12) << i;
    EXPECT_LT((half.X_TTs * p + p).norm(), 1e-12) << i;
  }
  EXPECT_EQ(half.feature_map[0], 34);  // (−,−) ↔ (+,+)

  // The 9 x 6 board's corners alone are half-turn symmetric: its colours break it.
  PlanarTarget uncoloured = board;
  uncoloured.first_square = 0;
  uncoloured.symmetries = FindSymmetries(uncoloured);
  EXPECT_EQ(Angles(uncoloured), V{180});

  // A square 2 x 2 grid on a square plate: the quarter-turns, 90° taking x to y.
  PlanarTarget square = PlanarTarget::PaperSquare(0.1);
  square.symmetries = FindSymmetries(square);
  ASSERT_EQ(Angles(square), (V{90, 180, 270}));
  EXPECT_LT(
      (square.symmetries[0].X_TTs * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(0, 1, 0)).norm(),
      1e-15);
  // (−,−) (+,−) (+,+) (−,+): a quarter-turn takes each corner to the next.
  EXPECT_EQ(square.symmetries[0].feature_map, (std::vector<int>{1, 2, 3, 0}));
  // A marker, a rectangular plate, a different radius or a point off by more than the
  // tolerance break symmetries; a point off by less does not.
  PlanarTarget t = square;
  t.plate_width_m = 0.3;
  EXPECT_EQ(Angles(FindSymmetries(t)), V{180});
  t = square;
  t.markers.push_back({Eigen::Vector3d(0.0, -0.05, 0.0), FeatureKind::kDisc, 0.004});
  EXPECT_TRUE(FindSymmetries(t).empty());
  t.markers.push_back({Eigen::Vector3d(0.0, 0.05, 0.0), FeatureKind::kDisc, 0.004});
  EXPECT_EQ(Angles(FindSymmetries(t)), V{180});
  t = square;
  t.features[0].radius_m = 0.001;
  EXPECT_TRUE(FindSymmetries(t).empty());
  t = square;
  t.features[0].p_TF_T.x() += 1e-7;
  EXPECT_EQ(FindSymmetries(t).size(), 3u);
  t.features[0].p_TF_T.x() += 1e-5;
  EXPECT_TRUE(FindSymmetries(t).empty());
}

// A writable copy of paper-dots with edits.
class BadAsset : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("pulsevs_bad_asset_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    for (const char* f : {"target.yaml", "plate.obj", "texture.png"}) {
      fs::copy_file(kAssets + "/targets/paper-dots/" + f, dir_ / f);
    }
  }
  void Replace(const std::string& file, const std::string& from, const std::string& to) {
    std::string s = ReadFile((dir_ / file).string());
    const size_t at = s.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    s.replace(at, from.size(), to);
    std::ofstream((dir_ / file).string(), std::ios::binary) << s;
  }
  std::string Error() {
    return ErrorOf([&] { LoadTarget(dir_.string()); });
  }
  fs::path dir_;
};

TEST_F(BadAsset, CopyLoads) { EXPECT_EQ(Error(), ""); }

TEST_F(BadAsset, MissingTarget) {
  const std::string e = ErrorOf([] { LoadTarget("no-such-target", kAssets); });
  EXPECT_NE(e.find("no-such-target"), std::string::npos) << e;
  EXPECT_NE(e.find("paper-dots"), std::string::npos) << e;  // lists the known ones
  fs::remove(dir_ / "target.yaml");
  EXPECT_NE(Error().find("cannot read"), std::string::npos) << Error();
}

TEST_F(BadAsset, MalformedYaml) {
  Replace("target.yaml", "features:", "features: [");
  EXPECT_NE(Error().find("malformed YAML"), std::string::npos) << Error();
}

TEST_F(BadAsset, UnknownKey) {
  Replace("target.yaml", "grid:", "gird: 1\ngrid:");
  EXPECT_NE(Error().find("gird"), std::string::npos) << Error();
}

TEST_F(BadAsset, MissingTexture) {
  fs::remove(dir_ / "texture.png");
  EXPECT_NE(Error().find("texture.png"), std::string::npos) << Error();
}

TEST_F(BadAsset, MissingMesh) {
  fs::remove(dir_ / "plate.obj");
  EXPECT_NE(Error().find("plate.obj"), std::string::npos) << Error();
}

TEST_F(BadAsset, ZeroSizeTexture) {
  // A PNG whose IHDR says 0 x 0.
  const unsigned char png[] = {0x89, 'P', 'N', 'G', 0x0d, 0x0a, 0x1a, 0x0a, 0, 0, 0,
                               13,   'I', 'H', 'D', 'R',  0,    0,    0,    0, 0, 0,
                               0,    0,   8,   0,   0,    0,    0,    0,    0, 0, 0};
  std::ofstream((dir_ / "texture.png").string(), std::ios::binary)
      .write(reinterpret_cast<const char*>(png), sizeof(png));
  const std::string e = Error();
  EXPECT_NE(e.find("texture.png"), std::string::npos) << e;
}

TEST_F(BadAsset, NotAPngTexture) {
  std::ofstream((dir_ / "texture.png").string()) << "not a png";
  EXPECT_NE(Error().find("PNG"), std::string::npos) << Error();
}

TEST_F(BadAsset, FeatureOffThePlate) {
  Replace("target.yaml", "p: [-0.05, -0.05, 0]", "p: [-0.07, -0.05, 0]");
  const std::string e = Error();
  EXPECT_NE(e.find("not on the mesh"), std::string::npos) << e;
  EXPECT_NE(e.find("features[0]"), std::string::npos) << e;
}

TEST_F(BadAsset, FeatureOffThePlane) {
  Replace("target.yaml", "p: [-0.05, -0.05, 0]", "p: [-0.05, -0.05, 0.001]");
  EXPECT_NE(Error().find("z = 0"), std::string::npos) << Error();
}

TEST_F(BadAsset, MeshNotPlanarOrNotThePlate) {
  Replace("plate.obj", "v 0.075 0.075 0", "v 0.075 0.075 0.01");
  EXPECT_NE(Error().find("planar"), std::string::npos) << Error();
  SetUp();
  Replace("plate.obj", "v 0.075 -0.075 0", "v 0.06 -0.075 0");
  Replace("plate.obj", "v 0.075 0.075 0", "v 0.06 0.075 0");
  EXPECT_NE(Error().find("plate_size"), std::string::npos) << Error();
}

TEST_F(BadAsset, BadValues) {
  Replace("target.yaml", "radius: 0.009", "radius: -1");
  EXPECT_NE(Error().find("radius"), std::string::npos) << Error();
  SetUp();
  Replace("target.yaml", "kind: disc", "kind: blob");
  EXPECT_NE(Error().find("blob"), std::string::npos) << Error();
  SetUp();
  Replace("target.yaml", "texture_size: [3072, 3072]", "texture_size: [4096, 3072]");
  EXPECT_NE(Error().find("texture_size"), std::string::npos) << Error();
}

// The stated symmetry must be the layout's; first_square only on a grid of corners.
TEST_F(BadAsset, StatedSymmetryMustMatchTheLayout) {
  Replace("target.yaml", "symmetry: [0]", "symmetry: [0, 180]");
  const std::string e = Error();
  EXPECT_NE(e.find("target.yaml"), std::string::npos) << e;
  EXPECT_NE(e.find("symmetry"), std::string::npos) << e;
  EXPECT_NE(e.find("are [0] degrees, but the file states [0, 180]"), std::string::npos) << e;
  SetUp();
  Replace("target.yaml", "symmetry: [0]", "symmetry: [0, 90, 180, 270, 0]");
  EXPECT_NE(Error().find("at most 4 angles"), std::string::npos) << Error();
  SetUp();
  Replace("target.yaml", "symmetry: [0]\n", "");
  EXPECT_EQ(Error(), "");  // optional
  SetUp();
  Replace("target.yaml", "symmetry: [0]", "first_square: black");
  EXPECT_NE(Error().find("first_square: the colour of a checkerboard's first square"),
            std::string::npos)
      << Error();
}

TEST_F(BadAsset, PrintAndItsGrays) {
  EXPECT_EQ(LoadTarget(dir_.string()).print, TargetPrint::kDiscs);
  Replace("target.yaml", "print: discs", "print: vector");
  EXPECT_NE(Error().find("print"), std::string::npos) << Error();
  EXPECT_NE(Error().find("'vector'"), std::string::npos) << Error();
  SetUp();
  Replace("target.yaml", "print: discs", "print: texture");
  EXPECT_EQ(LoadTarget(dir_.string()).print, TargetPrint::kTexture);
  SetUp();
  Replace("target.yaml", "print: discs", "print: discs\nink_gray: 40\npaper_gray: 30");
  EXPECT_NE(Error().find("ink_gray 40 paper_gray 30"), std::string::npos) << Error();
  SetUp();
  Replace("target.yaml", "print: discs", "print: discs\nink_gray: 20\npaper_gray: 230");
  const TargetAsset a = LoadTarget(dir_.string());
  EXPECT_EQ(a.ink_gray, 20);
  EXPECT_EQ(a.paper_gray, 230);
  // A print of discs needs discs: a corner feature is refused, by its index.
  SetUp();
  Replace("target.yaml", "{kind: disc, p: [0.05, -0.05, 0], radius: 0.009}",
          "{kind: corner, p: [0.05, -0.05, 0]}");
  EXPECT_NE(Error().find("features[1] is a corner"), std::string::npos) << Error();
}

TEST_F(BadAsset, MeshRecordsAreChecked) {
  Replace("plate.obj", "vt 0 1", "vt nan 1");
  EXPECT_NE(Error().find("plate.obj:9: malformed record, expected 'vt u v'"), std::string::npos)
      << Error();
  SetUp();
  Replace("plate.obj", "f 1/1/1 3/3/1 4/4/1", "f 1/1/1 3/3/1 9/4/1");
  EXPECT_NE(Error().find("refers to no vertex"), std::string::npos) << Error();
  SetUp();  // degenerate triangles only: every face repeats one vertex
  Replace("plate.obj", "f 1/1/1 2/2/1 3/3/1", "f 1/1/1 2/2/1 2/2/1");
  Replace("plate.obj", "f 1/1/1 3/3/1 4/4/1", "f 1/1/1 3/3/1 1/1/1");
  EXPECT_NE(Error().find("no triangle of non-zero area"), std::string::npos) << Error();
}

TEST_F(BadAsset, GridSizeIsBoundedBeforeItIsMultiplied) {
  // 65536 x 65536 overflows an int product: refused on its own bounds.
  Replace("target.yaml", "grid: {rows: 0, cols: 0}", "grid: {rows: 65536, cols: 65536}");
  const std::string e = Error();
  EXPECT_NE(e.find("grid"), std::string::npos) << e;
  EXPECT_NE(e.find("65536 x 65536"), std::string::npos) << e;
}

TEST_F(BadAsset, UnknownMarkerRole) {
  Replace("target.yaml", "role: orientation", "role: banana");
  EXPECT_NE(Error().find("banana"), std::string::npos) << Error();
}

TEST_F(BadAsset, InputsThatAreNotRegularFiles) {
  fs::remove(dir_ / "texture.png");
  fs::create_directory(dir_ / "texture.png");
  EXPECT_NE(Error().find("texture.png"), std::string::npos) << Error();
  fs::remove(dir_ / "texture.png");
  // A FIFO must be refused at once, not block waiting for a writer.
  ASSERT_EQ(::mkfifo((dir_ / "texture.png").c_str(), 0600), 0);
  EXPECT_NE(Error().find("texture.png"), std::string::npos) << Error();
  EXPECT_NE(ErrorOf([&] { ReadPngGray((dir_ / "texture.png").string()); }).find("is a FIFO"),
            std::string::npos);
  fs::remove(dir_ / "plate.obj");
  ASSERT_EQ(::mkfifo((dir_ / "plate.obj").c_str(), 0600), 0);
  EXPECT_NE(Error().find("plate.obj: is a FIFO, expected a regular file"), std::string::npos)
      << Error();
}

std::string BigEndian(std::uint32_t v) {
  return std::string{static_cast<char>(v >> 24), static_cast<char>(v >> 16),
                     static_cast<char>(v >> 8), static_cast<char>(v)};
}

// A PNG chunk: length, type, data, CRC-32 of type and data (PNG spec).
std::string Chunk(const std::string& type, const std::string& data) {
  const std::string body = type + data;
  std::uint32_t crc = 0xffffffffu;
  for (unsigned char c : body) {
    crc ^= c;
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
  }
  return BigEndian(static_cast<std::uint32_t>(data.size())) + body + BigEndian(~crc);
}

// A PNG whose header claims width x height gray pixels, with an empty image stream.
std::string PngHeader(std::uint32_t width, std::uint32_t height) {
  return std::string("\x89PNG\r\n\x1a\n", 8) +
         Chunk("IHDR", BigEndian(width) + BigEndian(height) + std::string("\x08\0\0\0\0", 5)) +
         Chunk("IDAT", "") + Chunk("IEND", "");
}

TEST_F(BadAsset, HugePngHeaderIsRefusedBeforeDecoding) {
  std::ofstream((dir_ / "texture.png").string(), std::ios::binary) << PngHeader(1000000, 1000000);
  const std::string e = ErrorOf([&] { ReadPngGray((dir_ / "texture.png").string()); });
  EXPECT_NE(e.find("1000000x1000000 pixels"), std::string::npos) << e;
  EXPECT_NE(Error().find("1000000x1000000"), std::string::npos) << Error();
  // A header within the bounds passes the size check (and then fails on the missing data).
  std::ofstream((dir_ / "texture.png").string(), std::ios::binary) << PngHeader(64, 32);
  EXPECT_EQ(ReadPngSize((dir_ / "texture.png").string()).width, 64);
}

TEST(TargetIo, AssetsRootFromEnvironment) {
  ::setenv("PULSEVS_ASSETS", "/nonexistent-assets", 1);
  EXPECT_EQ(AssetsRoot(), "/nonexistent-assets");
  EXPECT_NE(ErrorOf([] { LoadTarget("paper-dots"); }).find("/nonexistent-assets"),
            std::string::npos);
  ::unsetenv("PULSEVS_ASSETS");
  EXPECT_NE(AssetsRoot(), "/nonexistent-assets");
}

}  // namespace
}  // namespace pulsevs::io
