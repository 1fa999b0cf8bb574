// Per-frame cost of the renderer: Render() = draw + read back, at 640x480 and 1280x960, on
// the benchmark scene of `pulsevs bench render` (paper-dots plate covering half the frame,
// fronto-parallel). Context creation and target loading are outside the timed loop.
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <string>

#include "io/camera_io.h"
#include "io/png_io.h"
#include "io/target_io.h"
#include "renderer/renderer.h"

namespace {

using pulsevs::renderer::Renderer;

void BM_Render(benchmark::State& state, const std::string& camera_file, int msaa, bool post) {
  const std::string assets = std::string(PULSEVS_SOURCE_DIR) + "/assets";
  const pulsevs::PinholeCamera cam = pulsevs::io::LoadCamera(assets + "/cameras/" + camera_file);
  const pulsevs::io::TargetAsset t = pulsevs::io::LoadTarget("paper-dots", assets);
  pulsevs::renderer::RendererOptions o;
  o.formation.msaa_samples = msaa;
  if (post) {
    o.formation.noise_sigma = 2.0;
    o.formation.blur_sigma_px = 1.0;
  }
  Renderer r(o);
  r.LoadTarget(t.mesh_obj, pulsevs::io::DecodePngGray(t.texture_png, t.texture_path), t.lod_bias);
  const double area = t.target.plate_width_m * t.target.plate_height_m;
  const double z = std::sqrt(cam.fx * cam.fy * area / (0.5 * cam.width * cam.height));
  const pulsevs::Pose X_CT(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, z));
  pulsevs::Image8 img;
  r.Render(X_CT, cam, &img);
  for (auto _ : state) {
    r.Render(X_CT, cam, &img);
    benchmark::DoNotOptimize(img.data.data());
  }
  state.SetLabel(r.info().gl_renderer);
}

BENCHMARK_CAPTURE(BM_Render, 640x480, "default-640x480.yaml", 0, false)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);
BENCHMARK_CAPTURE(BM_Render, 1280x960, "default-1280x960.yaml", 0, false)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);
BENCHMARK_CAPTURE(BM_Render, 640x480_msaa4, "default-640x480.yaml", 4, false)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);
BENCHMARK_CAPTURE(BM_Render, 640x480_blur_noise, "default-640x480.yaml", 0, true)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MinTime(1.0);

}  // namespace

BENCHMARK_MAIN();
