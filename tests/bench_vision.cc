// Vision speed: pose estimation on synthetic correspondences, and detection + pose +
// covariance on rendered 640x480 frames (cold: no prior; tracking: prior given, as in the
// loop). Budgets (issue 4): paper-dots <= 0.15 ms, circle-grid <= 0.5 ms per frame.
#include <benchmark/benchmark.h>

#include <map>
#include <memory>
#include <random>

#include "io/png_io.h"
#include "io/target_io.h"
#include "renderer/renderer.h"
#include "vision/pipeline.h"
#include "vision/pose_estimator.h"
#include "vision/pose_filter.h"
#include "vision/pose_study.h"

namespace pulsevs::vision {
namespace {

void BM_EstimateSynthetic(benchmark::State& state, const char* pose) {
  const PlanarTarget t = PlanarTarget::PaperSquare();
  const PinholeCamera cam;
  const Pose X = NamedStudyPose(pose).X_CT;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 0.5);
  std::vector<std::vector<Correspondence>> sets(64);
  for (auto& s : sets) {
    for (std::size_t i = 0; i < t.features.size(); ++i) {
      Correspondence c;
      c.p_T = t.features[i].p_TF_T;
      c.uv = cam.ToPixel(ProjectNormalized(X * c.p_T)) + Eigen::Vector2d(n(rng), n(rng));
      c.sigma_px = 0.5;
      s.push_back(c);
    }
  }
  PoseEstimator est;
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(est.Estimate(sets[k++ % sets.size()], cam));
  }
}
BENCHMARK_CAPTURE(BM_EstimateSynthetic, tilted, "tilted")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_EstimateSynthetic, fronto, "fronto")->Unit(benchmark::kMicrosecond);

struct Frame {
  PlanarTarget target;
  Image8 image;
  Pose X;
};

const Frame& Rendered(const std::string& name) {
  static std::map<std::string, Frame> frames;
  auto it = frames.find(name);
  if (it != frames.end()) return it->second;
  static std::unique_ptr<renderer::Renderer> r = std::make_unique<renderer::Renderer>();
  const io::TargetAsset a = io::LoadTarget(name);
  r->LoadTarget(a.mesh_obj, io::DecodePngGray(a.texture_png, a.texture_path), a.lod_bias);
  Frame f{a.target, {}, NamedStudyPose("tilted").X_CT};
  r->Render(f.X, PinholeCamera{}, &f.image);
  return frames.emplace(name, std::move(f)).first->second;
}

void BM_Pipeline(benchmark::State& state, const char* target, bool tracking) {
  const Frame* f = nullptr;
  try {
    f = &Rendered(target);
  } catch (const std::exception& e) {
    state.SkipWithError(e.what());
    return;
  }
  const PinholeCamera cam;
  VisionPipeline p(f->target);
  for (auto _ : state) {
    const VisionResult r = p.Estimate(f->image, cam, tracking ? &f->X : nullptr);
    if (!r.ok()) state.SkipWithError(r.message.c_str());
    benchmark::DoNotOptimize(r.X_CT);
  }
}
BENCHMARK_CAPTURE(BM_Pipeline, paper_dots_cold, "paper-dots", false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Pipeline, paper_dots_tracking, "paper-dots", true)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Pipeline, circle_grid_cold, "circle-grid", false)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Pipeline, circle_grid_tracking, "circle-grid", true)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Pipeline, checkerboard_cold, "checkerboard", false)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Pipeline, checkerboard_tracking, "checkerboard", true)
    ->Unit(benchmark::kMicrosecond);

// The pose filter (vision/pose_filter.h): one piece of motion predicted (a control tick has
// one to a few), and one frame's correction after `pieces` pieces since the last (20: a frame
// period of single-piece ticks, latency 0; 80: latency 3 frames).
Pose Piece() { return Pose::Exp({0.05, -0.02, 0.1}, {0.3, -0.2, 0.5}, 0.002); }

vision::Matrix6d FilterCovariance() {
  vision::Matrix6d L = vision::Matrix6d::Identity() * 1e-4;
  L(3, 0) = 2e-5;
  return L * L.transpose();
}

void BM_PoseFilterPredict(benchmark::State& state) {
  vision::PoseFilter f;
  f.Predict(0.002, Piece());
  f.Correct(0.002, Pose(), FilterCovariance());
  const Pose d = Piece();
  double t = 0.002;
  for (auto _ : state) {
    t += 0.002;
    f.Predict(t, d);
    benchmark::DoNotOptimize(f.X());
  }
}
BENCHMARK(BM_PoseFilterPredict);

void BM_PoseFilterCorrect(benchmark::State& state) {
  const int pieces = static_cast<int>(state.range(0));
  vision::PoseFilter f;
  const vision::Matrix6d R = FilterCovariance();
  const Pose d = Piece();
  double t = 0.0;
  Pose X;
  for (int k = 0; k < pieces; ++k) f.Predict(t += 0.002, d);
  f.Correct(0.001, Pose(), R);
  for (auto _ : state) {
    state.PauseTiming();
    for (int k = 0; k < 20; ++k) {
      f.Predict(t += 0.002, d);
      X = X * d;
    }
    state.ResumeTiming();
    // Captured `pieces` pieces ago, mid-piece.
    benchmark::DoNotOptimize(f.Correct(t - 0.002 * pieces + 0.001, f.X(), R));
  }
}
BENCHMARK(BM_PoseFilterCorrect)->Arg(20)->Arg(80);

}  // namespace
}  // namespace pulsevs::vision

BENCHMARK_MAIN();
