#include "sim/robot_settings.h"

#include <filesystem>
#include <sstream>

#include "core/error.h"
#include "io/yaml_util.h"
#include "sim/robot_file.h"

namespace pulsevs::sim {
namespace {

Pose PoseOf(const io::YamlMap& m, const char* key) {
  const std::vector<double> a = m.GetDoubles(key);
  if (a.size() != 6) m.Fail(key, "expected [tx, ty, tz, rx, ry, rz] (m, rad)");
  const std::string p = Pose::TranslationThetaUProblem({a[0], a[1], a[2]}, {a[3], a[4], a[5]});
  if (!p.empty()) m.Fail(key, p);
  return Pose::FromTranslationThetaU({a[0], a[1], a[2]}, {a[3], a[4], a[5]});
}

double InRange(const io::YamlMap& m, const char* key, double fallback, double lo, double hi) {
  const double x = m.GetDouble(key, fallback);
  if (!(x >= lo && x <= hi)) {
    std::ostringstream os;
    os << "expected a value in [" << lo << ", " << hi << "], got " << x;
    m.Fail(key, os.str());
  }
  return x;
}

void LoadDrive(const io::YamlMap& d, RobotSettings* s) {
  const std::string mode = d.GetString("mode", "pi");
  if (mode == "pi") {
    s->drive = robot::DriveMode::kPi;
  } else if (mode == "ideal") {
    s->drive = robot::DriveMode::kIdeal;
  } else {
    d.Fail("mode", "expected pi or ideal, got '" + mode + "'");
  }
  s->bandwidth_hz = InRange(d, "bandwidth_hz", 0.0, 0.0, 1000.0);
  d.CheckNoUnknownKeys();
}

}  // namespace

Pose RobotSettings::DefaultCameraMount() {
  return Pose::FromTranslationThetaU({0.0, 0.05, 0.08}, Eigen::Vector3d::Zero());
}

RobotSettings LoadRobotSection(const io::YamlMap& m) {
  RobotSettings s;
  s.model = m.GetString("model", s.model);
  s.model_path = ResolveRobotPath(s.model);
  if (!std::filesystem::is_regular_file(s.model_path)) {
    m.Fail("model", "expected a robot name under assets/robots or a robot.yaml path, got '" +
                        s.model + "' (" + s.model_path + " not found)");
  }
  s.camera_at_flange = m.GetBool("camera_at_flange", false);
  if (m.Has("X_EC")) {
    if (s.camera_at_flange) m.Fail("X_EC", "give X_EC or camera_at_flange: true, not both");
    s.X_EC = PoseOf(m, "X_EC");
  } else if (s.camera_at_flange) {
    s.X_EC = Pose::Identity();
  }
  if (m.Has("base")) s.X_CsB = PoseOf(m, "base");
  s.physics_step = InRange(m, "physics_step", 0.0, 0.0, 0.01);
  if (m.Has("drive")) LoadDrive(m.GetMap("drive"), &s);
  s.friction_scale = InRange(m, "friction_scale", 1.0, 0.0, 100.0);
  const std::string jr = m.GetString("jacobian_refresh", "tick");
  if (!ParseJacobianRefresh(jr, &s.jacobian_refresh)) {
    m.Fail("jacobian_refresh", "expected tick or physics, got '" + jr + "'");
  }
  const std::string gc = m.GetString("gravity_compensation", "gravity");
  if (!robot::ParseGravityCompensation(gc, &s.gravity_compensation)) {
    m.Fail("gravity_compensation", "expected none, gravity or bias, got '" + gc + "'");
  }
  s.singular_sigma = InRange(m, "singular_sigma", s.singular_sigma, 0.0, 1.0);
  m.CheckNoUnknownKeys();
  return s;
}

robot::ArmDescription DescriptionFor(const RobotSettings& s) {
  robot::ArmDescription d = ReadArmDescription(s.model_path);
  if (s.physics_step > 0.0) d.physics_step = s.physics_step;
  if (s.bandwidth_hz > 0.0) {
    for (robot::JointSpec& j : d.joints) j.drive.bandwidth_hz = s.bandwidth_hz;
  }
  return d;
}

RobotPlantOptions PlantOptionsFor(const RobotSettings& s, double ts) {
  RobotPlantOptions o;
  o.arm.drive = s.drive;
  o.arm.gravity_compensation = s.gravity_compensation;
  o.arm.friction_scale = s.friction_scale;
  o.X_EC = s.X_EC;
  o.X_CsB = s.X_CsB;
  o.jacobian_refresh = s.jacobian_refresh;
  o.ts = ts;
  o.singular_sigma = s.singular_sigma;
  return o;
}

std::function<control::Plant*(control::Modulation)> RobotPlantHook(const RobotSettings& s,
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
