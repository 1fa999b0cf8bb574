#pragma once
// Scenario files (YAML): every parameter of the paper scenario, overridable. Unknown
// keys, wrong types and out-of-range values are InputErrors naming file, key and value.
//
//   name: paper
//   target: {side_m: 0.1}              # the 4-point square of the paper
//   desired_depth_m: 0.5               # D: X_C*T = (I, (0, 0, D))
//   initial: {paper_case: [10, 60, 180]}   # or {pose: [tx, ty, tz, rx, ry, rz]} (X_C*C0)
//        # absent: `pulsevs run` needs --case; elsewhere the paper case (10, 10, 180)
//        # (InitialPose below)
//   time: {ts: 0.002, tbar: 0.040}
//   control:
//     lambda: 1.0
//     e_final: 1.0e-3
//     quantization: nearest            # nearest | floor | ceil
//     duty_v: 0                        # 0 = tuned; else a multiple of ts/tbar in (0, 1]
//     duty_w: 0
//     pose_refresh: hold               # hold | every-tick | predict | poly1 | poly2
//     latency_frames: 0
//     pulse_phase_seed: 0              # 0: pulses locked to the frames; N: random phase
//     lost_policy: hold                # hold | predict | stop
//   run: {max_time_s: 0, stop_on_converge: false, converge_threshold: 0}
//        # max_time_s 0 = exactly the paper's N ticks; converge_threshold 0 = 2 e_final
//   modes: [gain, pwm, pfm]            # gain | pwm | pfm | pfm-grid, each at most once
//   vision:                            # optional: close the loop through rendered images
//                                      # (bounds: ValidateVision below)
//     target: paper-dots               # a name under assets/targets or a folder
//     camera: default-640x480          # a name under assets/cameras or a YAML path
//     noise_sigma: 0.0                 # additive Gaussian pixel noise, gray levels
//     blur_sigma_px: 0.0               # defocus blur
//     exposure: 1.0
//     contrast: 1.0
//     msaa: 0
//     drop_probability: 0.0            # each frame dropped independently
//     seed: 1                          # noise and drops
//     dump_images_every: 0             # frames; 0 = no image dumps
//     egl_platform: auto               # auto | surfaceless | device
//     occlude: {feature: 2, from_s: 1.0}   # optional: cover feature 2 from t = 1 s on
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "control/experiment.h"
#include "core/pose.h"
#include "sim/robot_settings.h"

namespace pulsevs::sim {

struct VisionSettings {
  std::string target = "paper-dots";
  std::string camera = "default-640x480";
  double noise_sigma = 0.0, blur_sigma_px = 0.0, exposure = 1.0, contrast = 1.0;
  int msaa = 0;
  double drop_probability = 0.0;
  std::uint64_t seed = 1;
  int dump_images_every = 0;
  std::string egl_platform = "auto";
  int occlude_feature = -1;  // vision.occlude: {feature: K, from_s: T}
  double occlude_from_s = 0.0;
};

struct ScenarioFile {
  std::string name = "paper";
  std::string path;  // empty for the built-in paper scenario
  control::ExperimentOptions options;
  // The initial pose X_C*C0, when the file gives one (a paper case or an explicit pose).
  std::optional<control::PaperCase> paper_case;
  std::optional<Pose> initial_pose;
  std::optional<VisionSettings> vision;  // absent: the ideal pose
  std::optional<RobotSettings> robot;    // absent: the free-flying camera (robot_settings.h)
};

// The paper scenario with its defaults (identical to assets/scenarios/paper.yaml).
ScenarioFile PaperScenario();
// Throws InputError (file, key, value) on any problem.
ScenarioFile LoadScenario(const std::string& path);
// The same with keys set over the file's (io::YamlOverride; `pulsevs vary`): validated as
// if the file said so.
// Each override: a dotted key and a YAML text (io::YamlMap::LoadFile).
ScenarioFile LoadScenario(const std::string& path,
                          const std::vector<std::pair<std::string, std::string>>& overrides);

// The one check of every vision and image-formation setting, used by LoadScenario and for
// each grid point of a study. The bounds are those of the renderer's
// ImageFormation::Validate() and of VisionLoopOptions::Validate() (each setting is checked
// on otherwise default options, so that a problem has one key), plus the EGL platform name
// (renderer::ParseEglPlatform) and sim's own sanity limits where those have none: noise σ
// at most 255 gray levels, exposure and contrast at most 100. Returns "" or what was
// expected with the value; *key (if given) is then the setting's key under `vision:`
// ("exposure", "occlude.from_s"). That the target and camera exist is checked where they
// are loaded.
std::string ValidateVision(const VisionSettings& v, std::string* key = nullptr);

// The initial pose X_C*C0 of a run: the paper case's (control::PaperInitialPose at the
// scenario's desired depth), else the explicit pose, else the default paper case
// (10, 10, 180) deg. (`pulsevs run` refuses a scenario with neither before asking.)
Pose InitialPose(const ScenarioFile& s);

// "a,b,c" → `count` finite numbers (io::SplitList, io::ParseFiniteNumbers); throws
// InputError naming `what` and the text otherwise.
std::vector<double> ParseNumberList(const std::string& text, std::size_t count,
                                    const std::string& what);

}  // namespace pulsevs::sim
