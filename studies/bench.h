#pragma once
// The bench back-ends (`pulsevs bench render`, `bench vision`, `bench loop`): per-frame
// costs, each returned as one JSON object.
#include <string>

#include "sim/still_image.h"

namespace pulsevs::studies {

// Times `frames` renders after the first frame (timed alone: first_frame_ms, where llvmpipe
// compiles the draw) and `warmup` untimed ones; returns JSON (median_ms, p90_ms, ...,
// context_ms, load_ms, first_frame_ms).
std::string BenchRender(const sim::RenderRequest& request, int frames, int warmup);

// `pulsevs bench vision`: detection + pose + covariance per rendered frame of `target`
// (tilted study pose), cold (no prior) and tracking (the true pose as prior). Returns JSON
// with median_ms (= tracking, as in the closed loop).
struct BenchVisionOptions {
  std::string target = "paper-dots";
  std::string camera;  // camera YAML; empty: the built-in 640x480
  int frames = 500, warmup = 20;
};
std::string BenchVision(const BenchVisionOptions& o);

// `pulsevs bench loop`: the closed loop per vision frame (render + detect + pose + the 20
// control ticks of one period) of `scenario` (default assets/scenarios/default.yaml; it needs
// a vision section, and dumps no images) in `mode`, on one worker; with a robot section the
// arm carries the camera. Reports the median and p90 interval between captures, the plant's
// share, and the render and vision means over every frame of the runs through the loop.
struct BenchLoopOptions {
  std::string scenario;
  std::string mode = "pfm";
};
std::string BenchLoop(const BenchLoopOptions& o);

}  // namespace pulsevs::studies
