// `pulsevs bench vision`: the per-frame cost of detection + pose + covariance.
#include <cstdio>
#include <memory>

#include "studies/bench.h"
#include "studies/rendered_pose_study.h"
#include "tools/commands.h"

namespace pulsevs::tools {

void RegisterBenchVisionCommand(CLI::App& app) {
  auto args = std::make_shared<studies::BenchVisionOptions>();
  CLI::App* c = BenchCommand(app)->add_subcommand(
      "vision", "Detection + pose + covariance per rendered frame (JSON with median_ms)");
  c->add_option("--target", args->target, "Target name under assets/targets")
      ->capture_default_str();
  c->add_option("--camera", args->camera, "Camera YAML; default: the built-in 640x480");
  c->add_option("--frames", args->frames, "Timed frames")->capture_default_str();
  c->add_option("--warmup", args->warmup, "Untimed frames first")->capture_default_str();
  c->callback([args]() { std::printf("%s\n", studies::BenchVision(*args).c_str()); });
}

}  // namespace pulsevs::tools
