#include "studies/bench.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <vector>

#include "core/error.h"
#include "io/camera_io.h"
#include "io/target_io.h"
#include "renderer/projection.h"
#include "renderer/renderer.h"
#include "studies/rendered_pose_study.h"
#include "studies/stats.h"
#include "vision/pipeline.h"
#include "vision/pose_study.h"

namespace pulsevs::studies {

using sim::RenderRequest;

namespace {

// Fronto-parallel, at the distance where the plate covers half the frame.
Pose HalfFrameView(const PlanarTarget& t, const PinholeCamera& cam) {
  const double area = t.plate_width_m * t.plate_height_m;
  const double z = std::sqrt(cam.fx * cam.fy * area / (0.5 * cam.width * cam.height));
  return Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, z));
}

// Fraction of the frame covered by the plate (its projected quad, unclipped).
double PlateFraction(const PlanarTarget& t, const Pose& X_CT, const PinholeCamera& cam) {
  const double hw = 0.5 * t.plate_width_m, hh = 0.5 * t.plate_height_m;
  const Eigen::Vector3d q[4] = {{-hw, -hh, 0}, {hw, -hh, 0}, {hw, hh, 0}, {-hw, hh, 0}};
  double area2 = 0.0;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector2d p = renderer::ProjectToPixel(X_CT, cam, q[k]);
    const Eigen::Vector2d n = renderer::ProjectToPixel(X_CT, cam, q[(k + 1) % 4]);
    area2 += p.x() * n.y() - n.x() * p.y();
  }
  return std::abs(0.5 * area2) / (static_cast<double>(cam.width) * cam.height);
}

}  // namespace

std::string BenchRender(const RenderRequest& a, int frames, int warmup) {
  if (frames < 1) throw InputError("--frames: expected at least 1");
  if (warmup < 0) throw InputError("--warmup: expected >= 0");
  const io::TargetAsset asset = io::LoadTarget(a.target);
  const PinholeCamera cam = io::LoadCamera(sim::CameraPathOf(a));
  const Pose X_CT = a.X_CT ? *a.X_CT : HalfFrameView(asset.target, cam);
  using Clock = std::chrono::steady_clock;
  auto ms = [](Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); };
  const auto t0 = Clock::now();
  renderer::Renderer r(sim::ValidRendererOptions(a));
  const auto t1 = Clock::now();
  sim::LoadAsset(asset, &r, a.lod_bias, a.print);
  const auto t2 = Clock::now();
  Image8 img;
  r.Render(X_CT, cam, &img);  // the first frame: llvmpipe compiles the draw's shaders here
  const auto t3 = Clock::now();
  for (int i = 0; i < warmup; ++i) r.Render(X_CT, cam, &img);
  std::vector<double> times;
  times.reserve(frames);
  for (int i = 0; i < frames; ++i) {
    const auto s = Clock::now();
    r.Render(X_CT, cam, &img);
    times.push_back(ms(Clock::now() - s));
  }
  double sum = 0.0;
  for (double t : times) sum += t;
  nlohmann::ordered_json j;
  j["frames"] = frames;
  j["median_ms"] = Percentile(times, 0.5);
  j["p90_ms"] = Percentile(times, 0.9);
  j["mean_ms"] = sum / times.size();
  j["min_ms"] = *std::min_element(times.begin(), times.end());
  j["width"] = cam.width;
  j["height"] = cam.height;
  j["target"] = asset.target.name;
  j["plate_fraction"] = PlateFraction(asset.target, X_CT, cam);
  j["print"] = NameOf(a.print.value_or(asset.print));
  j["msaa"] = a.renderer.formation.msaa_samples;
  j["post_process"] = a.renderer.formation.PostProcess();
  j["context_ms"] = ms(t1 - t0);
  j["load_ms"] = ms(t2 - t1);
  j["first_frame_ms"] = ms(t3 - t2);
  j["platform"] = r.info().platform;
  j["gl_vendor"] = r.info().gl_vendor;
  j["gl_renderer"] = r.info().gl_renderer;
  j["gl_version"] = r.info().gl_version;
  return j.dump();
}

std::string BenchVision(const BenchVisionOptions& o) {
  if (o.frames < 1 || o.warmup < 0) throw InputError("--frames >= 1 and --warmup >= 0");
  const io::TargetAsset asset = LoadImageAsset(o.target);
  PinholeCamera cam;
  if (!o.camera.empty()) cam = io::LoadCamera(o.camera);
  renderer::Renderer rend;
  sim::LoadAsset(asset, &rend);
  const Pose X = vision::NamedStudyPose("tilted").X_CT;
  Image8 img;
  rend.Render(X, cam, &img);
  vision::VisionPipeline pipe(asset.target);
  nlohmann::json j;
  j["target"] = asset.target.name;
  j["width"] = cam.width;
  j["height"] = cam.height;
  j["frames"] = o.frames;
  j["pose"] = "tilted";
  for (const bool tracking : {false, true}) {
    std::vector<double> ms;
    vision::Status st = vision::Status::kOk;
    for (int k = 0; k < o.warmup + o.frames; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      const vision::VisionResult r = pipe.Estimate(img, cam, tracking ? &X : nullptr);
      const auto t1 = std::chrono::steady_clock::now();
      if (k >= o.warmup) ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      st = r.status;
    }
    const std::string key = tracking ? "tracking" : "cold";
    j[key] = {{"median_ms", Percentile(ms, 0.5)},
              {"p90_ms", Percentile(ms, 0.9)},
              {"status", NameOf(st)}};
  }
  // The loop always has a prior (the previous estimate): its per-frame cost is median_ms.
  j["median_ms"] = j["tracking"]["median_ms"];
  j["note"] = "median_ms = tracking (prior given, as in the closed loop); cold = no prior";
  return j.dump(2);
}

}  // namespace pulsevs::studies
