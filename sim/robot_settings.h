#pragma once
// The scenario's `robot:` section: the camera is carried by an arm (sim/robot_plant.h)
// instead of flying free. Every key is optional; unknown keys and wrong values are
// InputErrors naming the file and key.
//
//   robot:
//     model: ur5e                    # a name under assets/robots, or a robot.yaml path
//     X_EC: [0.0, 0.05, 0.08, 0, 0, 0]   # the camera mount [tx, ty, tz, rx, ry, rz] (m, θu
//                                    # rad); default: this offset mount (p_CE ≠ 0: ᶜV_e has
//                                    # its skew term)
//     camera_at_flange: false        # true: X_EC = identity (not with X_EC)
//     base: [tx, ty, tz, rx, ry, rz] # X_C*B; default: the goal at home (robot_plant.h)
//     physics_step: 0                # s; 0: the model's (robot.yaml)
//     drive: {mode: pi, bandwidth_hz: 0}   # pi | ideal; bandwidth 0: robot.yaml's per joint
//     friction_scale: 1.0            # multiplies robot.yaml's friction; 0: none
//     jacobian_refresh: tick         # tick | physics
//     gravity_compensation: gravity  # none | gravity | bias
//     singular_sigma: 0.001          # σ_min(ᶜV_e ᵉJ_e) below this ends a run `singular`
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "control/schedule.h"
#include "core/pose.h"
#include "robot/arm.h"
#include "sim/robot_plant.h"

namespace pulsevs::io {
class YamlMap;
}  // namespace pulsevs::io

namespace pulsevs::sim {

struct RobotSettings {
  std::string model = "ur5e";
  std::string model_path;  // resolved robot.yaml
  Pose X_EC = DefaultCameraMount();
  bool camera_at_flange = false;
  std::optional<Pose> X_CsB;
  double physics_step = 0.0;  // 0: the model's
  robot::DriveMode drive = robot::DriveMode::kPi;
  double bandwidth_hz = 0.0;  // 0: the model's
  double friction_scale = 1.0;
  JacobianRefresh jacobian_refresh = JacobianRefresh::kTick;
  robot::GravityCompensation gravity_compensation = robot::GravityCompensation::kGravity;
  double singular_sigma = 1e-3;

  static Pose DefaultCameraMount();  // (I, (0, 0.05, 0.08))
};

RobotSettings LoadRobotSection(const io::YamlMap& robot_map);

// The arm's description with the settings' overrides (physics step, bandwidth) applied.
robot::ArmDescription DescriptionFor(const RobotSettings& s);
// The plant options for the settings and a control tick ts.
RobotPlantOptions PlantOptionsFor(const RobotSettings& s, double ts);
// A plant hook (control::ExperimentHooks::plant) for the settings: one ArmModel loaded now,
// a new RobotPlant for every run, owned by the hook.
std::function<control::Plant*(control::Modulation)> RobotPlantHook(const RobotSettings& s,
                                                                   double ts);

}  // namespace pulsevs::sim
