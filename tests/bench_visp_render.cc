// Per-frame cost of pulsevs's renderer next to ViSP's vpImageSimulator, in one process, on
// the paper-dots plate at 640x480 gray (fx = fy = 800, cx = 319.5, cy = 239.5):
//   small: X_CT = (θu = (20°, 15°, 5°), t = (0, 0, 0.6 m)), the plate ~12 % of the frame;
//   half:  fronto-parallel at the depth where the plate covers half of the frame.
// For each: pulsevs with the target's own print (analytic discs), pulsevs with the texture
// print, and ViSP (SIMPLE, i.e. nearest texel, of the same 3072x3072 texture; gray plan).
// Timed: Render() (draw + read back) and setCameraPosition() + getImage(). Before timing,
// the two texture images of each scene are compared (stderr) and written to
// /tmp/{pulsevs,visp}_<scene>.png.
// ViSP 3.5's headers are not C++20 (template-id constructors) and pulsevs's need it, so this
// file is compiled twice: with PULSEVS_BENCH_VISP_SIDE as C++17 (the ViSP simulator behind
// the plain interface below) and without it as C++20 (the benchmark).
// Run: bash scripts/bench-visp.sh [benchmark args...]  (builds build-visp/bin/bench_visp_render)
#include <cstdint>
#include <memory>

// The interface between the two halves: standard types only.
namespace pulsevs_bench_visp {

struct View {
  double t[3] = {0, 0, 0}, theta_u[3] = {0, 0, 0};  // X_CT: translation (m), θu (rad)
  double fx = 0, fy = 0, cx = 0, cy = 0;
  int width = 0, height = 0;
};

// vpImageSimulator (gray plan, SIMPLE interpolation, black background) of a plate of
// half-size hw x hh (m) centred on T's origin in z = 0, printed with `texels` (gray, rows
// top first): the texture's top-left texel at (-hw, -hh), its rows along +x, its columns
// along +y.
class Simulator {
 public:
  Simulator(const std::uint8_t* texels, int width, int height, double hw, double hh);
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;
  // Sets the pose and camera of the following Step()s (not timed).
  void SetView(const View& view);
  // One frame: setCameraPosition(cMo) and getImage(I, cam).
  void Step();
  const std::uint8_t* image() const;  // the last frame, view.width x view.height

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pulsevs_bench_visp

#ifdef PULSEVS_BENCH_VISP_SIDE
// ---- The ViSP half (C++17) ----
#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpColVector.h>
#include <visp3/core/vpColor.h>
#include <visp3/core/vpHomogeneousMatrix.h>
#include <visp3/core/vpImage.h>
#include <visp3/robot/vpImageSimulator.h>

#include <cstring>

namespace pulsevs_bench_visp {

struct Simulator::Impl {
  vpImageSimulator sim{vpImageSimulator::GRAY_SCALED};
  vpHomogeneousMatrix cMo;
  vpCameraParameters cam;
  vpImage<unsigned char> I;
};

Simulator::Simulator(const std::uint8_t* texels, int width, int height, double hw, double hh)
    : impl_(std::make_unique<Impl>()) {
  vpImage<unsigned char> texture(static_cast<unsigned>(height), static_cast<unsigned>(width));
  std::memcpy(texture.bitmap, texels, static_cast<std::size_t>(width) * height);
  // vpImageSimulator::init's order: top-left, top-right, bottom-right, bottom-left texel.
  const double corners[4][2] = {{-hw, -hh}, {hw, -hh}, {hw, hh}, {-hw, hh}};
  vpColVector X[4];
  for (int k = 0; k < 4; ++k) {
    X[k].resize(3);
    X[k][0] = corners[k][0];
    X[k][1] = corners[k][1];
    X[k][2] = 0.0;
  }
  impl_->sim.setInterpolationType(vpImageSimulator::SIMPLE);
  impl_->sim.setCleanPreviousImage(true, vpColor::black);
  impl_->sim.init(texture, X);
}

Simulator::~Simulator() = default;

void Simulator::SetView(const View& v) {
  impl_->cMo =
      vpHomogeneousMatrix(v.t[0], v.t[1], v.t[2], v.theta_u[0], v.theta_u[1], v.theta_u[2]);
  impl_->cam = vpCameraParameters(v.fx, v.fy, v.cx, v.cy);
  impl_->I.resize(static_cast<unsigned>(v.height), static_cast<unsigned>(v.width));
}

void Simulator::Step() {
  impl_->sim.setCameraPosition(impl_->cMo);
  impl_->sim.getImage(impl_->I, impl_->cam);
}

const std::uint8_t* Simulator::image() const { return impl_->I.bitmap; }

}  // namespace pulsevs_bench_visp

#else
// ---- The benchmark (C++20) ----
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/pose.h"
#include "io/png_io.h"
#include "io/target_io.h"
#include "renderer/renderer.h"
#include "sim/still_image.h"

namespace {

using pulsevs::Image8;
using pulsevs::PinholeCamera;
using pulsevs::Pose;
using pulsevs_bench_visp::Simulator;
namespace io = pulsevs::io;
namespace renderer = pulsevs::renderer;

struct Scene {
  std::string name;
  Pose X_CT;
  double plate_fraction = 0.0;  // area of the projected plate over the frame's
};

// Area of the plate's image (its 4 projected corners, shoelace) over the frame's area.
double PlateFraction(const Pose& X_CT, const PinholeCamera& cam, double hw, double hh) {
  const Eigen::Vector3d c[4] = {{-hw, -hh, 0}, {hw, -hh, 0}, {hw, hh, 0}, {-hw, hh, 0}};
  Eigen::Vector2d uv[4];
  for (int k = 0; k < 4; ++k) uv[k] = cam.ToPixel(pulsevs::ProjectNormalized(X_CT * c[k]));
  double twice_area = 0.0;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector2d& a = uv[k];
    const Eigen::Vector2d& b = uv[(k + 1) % 4];
    twice_area += a.x() * b.y() - b.x() * a.y();
  }
  return 0.5 * std::abs(twice_area) / (cam.width * cam.height);
}

std::vector<Scene> Scenes(const io::TargetAsset& asset, const PinholeCamera& cam) {
  const double w = asset.target.plate_width_m, h = asset.target.plate_height_m;
  const double z_half = std::sqrt(cam.fx * cam.fy * w * h / (0.5 * cam.width * cam.height));
  std::vector<Scene> s = {
      {"small", Pose::FromTranslationThetaU({0, 0, 0.6}, {0.349, 0.262, 0.087})},
      {"half", Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, z_half))},
  };
  for (Scene& scene : s) scene.plate_fraction = PlateFraction(scene.X_CT, cam, 0.5 * w, 0.5 * h);
  return s;
}

std::unique_ptr<Simulator> MakeVispSimulator(const io::TargetAsset& asset) {
  const Image8 tex = io::DecodePngGray(asset.texture_png, asset.texture_path);
  return std::make_unique<Simulator>(tex.data.data(), tex.width, tex.height,
                                     0.5 * asset.target.plate_width_m,
                                     0.5 * asset.target.plate_height_m);
}

pulsevs_bench_visp::View ViewOf(const Pose& X_CT, const PinholeCamera& cam) {
  pulsevs_bench_visp::View v;
  const Eigen::Vector3d t = X_CT.translation(), tu = X_CT.ThetaU();
  for (int i = 0; i < 3; ++i) {
    v.t[i] = t[i];
    v.theta_u[i] = tu[i];
  }
  v.fx = cam.fx;
  v.fy = cam.fy;
  v.cx = cam.cx;
  v.cy = cam.cy;
  v.width = cam.width;
  v.height = cam.height;
  return v;
}

// Everything set up once, outside the timed loops (context creation, texture decoding).
struct Bench {
  PinholeCamera cam;  // default: 640x480, fx = fy = 800, cx = 319.5, cy = 239.5
  io::TargetAsset asset = io::LoadTarget("paper-dots");
  renderer::Renderer discs, texture;
  std::unique_ptr<Simulator> visp;
  std::vector<Scene> scenes;

  Bench() : visp(MakeVispSimulator(asset)), scenes(Scenes(asset, cam)) {
    pulsevs::sim::LoadAsset(asset, &discs);
    pulsevs::sim::LoadAsset(asset, &texture, std::nullopt, io::TargetPrint::kTexture);
  }
};

// The texture print of pulsevs against ViSP's image of the same texture, per scene.
void CompareImages(Bench& b) {
  for (const Scene& s : b.scenes) {
    Image8 ours, theirs;
    b.texture.Render(s.X_CT, b.cam, &ours);
    b.visp->SetView(ViewOf(s.X_CT, b.cam));
    b.visp->Step();
    theirs.Resize(b.cam.width, b.cam.height);
    std::memcpy(theirs.data.data(), b.visp->image(), theirs.data.size());
    double sum = 0.0;
    long over64 = 0;
    for (std::size_t i = 0; i < ours.data.size(); ++i) {
      const int d = std::abs(int{ours.data[i]} - int{theirs.data[i]});
      sum += d;
      over64 += d > 64 ? 1 : 0;
    }
    io::WritePng("/tmp/pulsevs_" + s.name + ".png", ours);
    io::WritePng("/tmp/visp_" + s.name + ".png", theirs);
    std::fprintf(stderr,
                 "%s: plate %.1f %% of the frame; pulsevs_texture vs visp_simple: mean |diff| "
                 "%.3f gray, %ld of %zu pixels differ by > 64\n",
                 s.name.c_str(), 100.0 * s.plate_fraction, sum / ours.data.size(), over64,
                 ours.data.size());
  }
}

void BM_Pulsevs(benchmark::State& state, renderer::Renderer* r, const Bench* b, const Scene* s) {
  Image8 img;
  r->Render(s->X_CT, b->cam, &img);
  for (auto _ : state) {
    r->Render(s->X_CT, b->cam, &img);
    benchmark::DoNotOptimize(img.data.data());
    benchmark::ClobberMemory();
  }
}

void BM_Visp(benchmark::State& state, Bench* b, const Scene* s) {
  b->visp->SetView(ViewOf(s->X_CT, b->cam));
  for (auto _ : state) {
    b->visp->Step();
    benchmark::DoNotOptimize(b->visp->image());
    benchmark::ClobberMemory();
  }
}

void Register(Bench& b) {
  for (const Scene& s : b.scenes) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "plate %.1f %%", 100.0 * s.plate_fraction);
    const std::string label = buf, name = s.name + "/";
    std::vector<benchmark::internal::Benchmark*> bms = {
        benchmark::RegisterBenchmark((name + "pulsevs_discs").c_str(),
                                     [&b, &s, label](benchmark::State& st) {
                                       BM_Pulsevs(st, &b.discs, &b, &s);
                                       st.SetLabel(label);
                                     }),
        benchmark::RegisterBenchmark((name + "pulsevs_texture").c_str(),
                                     [&b, &s, label](benchmark::State& st) {
                                       BM_Pulsevs(st, &b.texture, &b, &s);
                                       st.SetLabel(label);
                                     }),
        benchmark::RegisterBenchmark((name + "visp_simple").c_str(),
                                     [&b, &s, label](benchmark::State& st) {
                                       BM_Visp(st, &b, &s);
                                       st.SetLabel(label);
                                     }),
    };
    for (benchmark::internal::Benchmark* bm : bms) {
      bm->Unit(benchmark::kMillisecond)->UseRealTime();
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  Bench b;
  std::fprintf(stderr, "GL renderer: %s\n", b.discs.info().gl_renderer.c_str());
  CompareImages(b);
  Register(b);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
#endif  // PULSEVS_BENCH_VISP_SIDE
