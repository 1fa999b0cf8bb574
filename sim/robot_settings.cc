#include "sim/robot_settings.h"

#include <filesystem>
#include <sstream>

#include "core/error.h"
#include "io/yaml_util.h"
#include "sim/robot_file.h"

namespace pulsevs::sim {
Pose RobotSection::DefaultCameraMount() {
  return Pose::FromTranslationThetaU({0.0, 0.05, 0.08}, Eigen::Vector3d::Zero());
}

Pose RobotSection::CameraMount() const {
  if (X_EC) return *X_EC;
  return camera_at_flange ? Pose::Identity() : DefaultCameraMount();
}

std::string RobotSection::DriveModeProblem(const robot::DriveMode& m) {
  if (m != robot::DriveMode::kOff) return "";
  return "expected pi or ideal, got 'off'";
}

void CheckRobotSection(const io::YamlMap& m, RobotSection* s) {
  s->model_path = ResolveRobotPath(s->model);
  if (!std::filesystem::is_regular_file(s->model_path)) {
    m.Fail("model", "expected a robot name under assets/robots or a robot.yaml path, got '" +
                        s->model + "' (" + s->model_path + " not found)");
  }
  if (s->X_EC && s->camera_at_flange) {
    m.Fail("X_EC", "give X_EC or camera_at_flange: true, not both");
  }
}

robot::ArmDescription DescriptionFor(const RobotSection& s) {
  robot::ArmDescription d = ReadArmDescription(s.model_path);
  if (s.physics_step > 0.0) d.physics_step = s.physics_step;
  if (s.bandwidth_hz > 0.0) {
    for (robot::JointSpec& j : d.joints) j.drive.bandwidth_hz = s.bandwidth_hz;
  }
  return d;
}

RobotPlantOptions PlantOptionsFor(const RobotSection& s, double ts) {
  RobotPlantOptions o = s.plant;
  o.X_EC = s.CameraMount();
  o.ts = ts;
  return o;
}

std::function<control::Plant*(control::Modulation)> RobotPlantHook(const RobotSection& s,
                                                                   double ts) {
  struct State {
    std::shared_ptr<const robot::ArmModel> model;
    RobotPlantOptions options;
    std::vector<std::unique_ptr<RobotPlant>> plants;
  };
  auto st = std::make_shared<State>();
  st->model = robot::ArmModel::Load(DescriptionFor(s));
  st->options = PlantOptionsFor(s, ts);
  return [st](control::Modulation) -> control::Plant* {
    st->plants.push_back(std::make_unique<RobotPlant>(st->model, st->options));
    return st->plants.back().get();
  };
}

}  // namespace pulsevs::sim
