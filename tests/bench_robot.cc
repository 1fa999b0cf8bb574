// One control tick of the UR5e: 4 physics steps of 0.5 ms (PI drives, gravity compensation,
// implicit friction), then ᵉJ_e at the new state and eq. 22 for the next command.
#include <benchmark/benchmark.h>

#include "control/joint_law.h"
#include "robot/arm.h"
#include "sim/robot_file.h"

namespace {

using namespace pulsevs;

void BM_Ur5eControlTick(benchmark::State& state) {
  const auto model =
      sim::LoadArmModel(std::string(PULSEVS_SOURCE_DIR) + "/assets/robots/ur5e/robot.yaml");
  robot::Arm arm(model, robot::ArmOptions{}, model->home());
  const Pose X_EC =
      Pose::FromTranslationThetaU(Eigen::Vector3d(0, 0, 0.05), Eigen::Vector3d::Zero());
  control::JointLawOptions law;
  law.max_speed = model->max_speed();
  robot::Matrix6Xd J(6, 6);
  Pose X_BE;
  Vector6d xi;
  xi << 0.01, -0.02, 0.015, 0.05, -0.03, 0.02;
  Eigen::VectorXd qd = Eigen::VectorXd::Zero(6);
  int k = 0;
  for (auto _ : state) {
    // A PWM-like command: the rotation channel pulses on and off every 10 ticks.
    Vector6d cmd = xi;
    if ((k++ / 10) % 2) cmd.tail<3>().setZero();
    const robot::ArmStepReport& r = arm.Step(qd, 0.002);
    benchmark::DoNotOptimize(r.q.data());
    arm.JacobianE(&J, &X_BE);
    qd = control::JointVelocities(cmd, X_EC, J, law).qd;
    benchmark::DoNotOptimize(qd.data());
    if (k % 2000 == 0) arm.Reset(model->home());  // stay in the workspace
  }
}
BENCHMARK(BM_Ur5eControlTick)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_Ur5eJacobian(benchmark::State& state) {
  const auto model =
      sim::LoadArmModel(std::string(PULSEVS_SOURCE_DIR) + "/assets/robots/ur5e/robot.yaml");
  robot::Matrix6Xd J(6, 6);
  Pose X;
  const Eigen::VectorXd q = model->home();
  for (auto _ : state) {
    model->chain().JacobianE(q, &J, &X);
    benchmark::DoNotOptimize(J.data());
  }
}
BENCHMARK(BM_Ur5eJacobian);

void BM_JointLaw(benchmark::State& state) {
  const auto model =
      sim::LoadArmModel(std::string(PULSEVS_SOURCE_DIR) + "/assets/robots/ur5e/robot.yaml");
  const robot::Matrix6Xd J = model->JacobianE(model->home());
  control::JointLawOptions law;
  law.max_speed = model->max_speed();
  Vector6d xi;
  xi << 0.01, -0.02, 0.015, 0.05, -0.03, 0.02;
  for (auto _ : state) {
    benchmark::DoNotOptimize(control::JointVelocities(xi, Pose::Identity(), J, law).qd.data());
  }
}
BENCHMARK(BM_JointLaw);

}  // namespace

BENCHMARK_MAIN();
