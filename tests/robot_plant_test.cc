// The robot as the plant of the loop (sim/robot_plant.h) and the scenario's robot section.
#include "sim/robot_plant.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "control/experiment.h"
#include "control/pbvs.h"
#include "sim/robot_file.h"
#include "sim/robot_settings.h"
#include "sim/run_scenario.h"
#include "sim/scenario.h"
#include "test_util.h"

namespace pulsevs::sim {
namespace {

namespace fs = std::filesystem;

std::string RobotYaml(const std::string& name) {
  return std::string(PULSEVS_SOURCE_DIR) + "/assets/robots/" + name + "/robot.yaml";
}

std::shared_ptr<const robot::ArmModel> Model(const std::string& name, double physics_step = 0.0) {
  robot::ArmDescription d = ReadArmDescription(RobotYaml(name));
  if (physics_step > 0.0) d.physics_step = physics_step;
  return robot::ArmModel::Load(d);
}

// The free-flying limit: ideal drive, no friction, ᵉJ_e at every physics step, C at E.
RobotPlantOptions LimitOptions() {
  RobotPlantOptions o;
  o.arm.drive = robot::DriveMode::kIdeal;
  o.arm.friction_scale = 0.0;
  o.jacobian_refresh = JacobianRefresh::kPhysics;
  o.X_EC = Pose::Identity();
  return o;
}

// Records the true pose at every tick.
class PoseLog final : public control::TickObserver {
 public:
  void OnTick(const control::TickRecord& r) override { poses.push_back(r.X_CsC); }
  std::vector<Pose> poses;
};

control::ExperimentOptions PwmRun() {
  control::ExperimentOptions o;
  o.modes = {control::Modulation::kPwm};
  o.max_time_s = 1.0;
  return o;
}

// The largest deviation (m, rad) of the camera trajectory on the plant from the free-flying
// one, over a PWM run of (10, 10, 30) deg.
std::pair<double, double> DeviationFromFreeFlying(double physics_step) {
  const control::ExperimentOptions o = PwmRun();
  const Pose X0 = control::PaperInitialPose({10, 10, 30}, o.depth_m);
  PoseLog free_log, robot_log;
  control::ExperimentHooks ff;
  ff.observer = [&](control::Modulation) { return &free_log; };
  control::RunExperiment(o, X0, ff);
  RobotPlant plant(Model("ur5e", physics_step), LimitOptions());
  control::ExperimentHooks rh;
  rh.observer = [&](control::Modulation) { return &robot_log; };
  rh.plant = [&](control::Modulation) { return &plant; };
  const control::ExperimentResult r = control::RunExperiment(o, X0, rh);
  EXPECT_EQ(r.runs[0].result.status, control::RunStatus::kTimeLimit) << r.runs[0].result.message;
  EXPECT_EQ(free_log.poses.size(), robot_log.poses.size());
  double dt = 0.0, dr = 0.0;
  for (std::size_t i = 0; i < std::min(free_log.poses.size(), robot_log.poses.size()); ++i) {
    const Pose D = free_log.poses[i].inverse() * robot_log.poses[i];
    dt = std::max(dt, (free_log.poses[i].translation() - robot_log.poses[i].translation()).norm());
    dr = std::max(dr, D.ThetaU().norm());
  }
  return {dt, dr};
}

TEST(RobotPlant, FreeFlyingLimitConvergesAtTheIntegratorsOrder) {
  std::vector<std::pair<double, double>> dev;
  for (double h : {0.001, 0.0005, 0.00025}) {
    dev.push_back(DeviationFromFreeFlying(h));
    std::printf("physics step %.5g s: deviation %.3e m, %.3e rad\n", h, dev.back().first,
                dev.back().second);
  }
  // The joint-space Euler step with ᵉJ_e held over it is first order: halving h halves the
  // deviation.
  for (int k = 0; k + 1 < 3; ++k) {
    EXPECT_NEAR(dev[k].first / dev[k + 1].first, 2.0, 0.3) << k;
    EXPECT_NEAR(dev[k].second / dev[k + 1].second, 2.0, 0.3) << k;
  }
  EXPECT_LT(dev[2].first, 1e-5);
  EXPECT_LT(dev[2].second, 1e-5);
}

// Forwards to a RobotPlant and checks, after every piece with one channel off that covers
// a whole physics step, that eq. 22 sent nothing to that channel's joints.
class ChannelCheck final : public control::Plant {
 public:
  explicit ChannelCheck(RobotPlant* p) : p_(p) {}
  void Reset(const Pose& X) override { p_->Reset(X); }
  control::PlantFault Advance(const Eigen::Vector3d& v, const Eigen::Vector3d& w,
                              double tau) override {
    const control::PlantFault f = p_->Advance(v, w, tau);
    if (tau >= p_->arm().model().physics_step()) {
      const Eigen::VectorXd& qd = p_->qd_cmd();
      if (v.isZero(0.0) && !w.isZero(0.0)) {
        ++v_off;
        max_leak = std::max(max_leak, qd.head<3>().cwiseAbs().maxCoeff());
        EXPECT_GT(qd.tail<3>().cwiseAbs().maxCoeff(), 0.0);
      }
      if (w.isZero(0.0) && !v.isZero(0.0)) {
        ++w_off;
        max_leak = std::max(max_leak, qd.tail<3>().cwiseAbs().maxCoeff());
        EXPECT_GT(qd.head<3>().cwiseAbs().maxCoeff(), 0.0);
      }
    }
    return f;
  }
  const Pose& X_CsC() const override { return p_->X_CsC(); }
  RobotPlant* p_;
  int v_off = 0, w_off = 0;
  double max_leak = 0.0;
};

TEST(RobotPlant, GantryWithTheCameraAtTheWristCentreKeepsThePulsesPerChannel) {
  RobotPlantOptions po;
  po.X_EC = Pose::Identity();
  RobotPlant plant(Model("gantry-wrist"), po);
  // Direct: a translation-only and a rotation-only twist.
  plant.Reset(control::PaperInitialPose({10, 10, 30}, 0.5));
  plant.Advance({0.01, -0.02, 0.01}, Eigen::Vector3d::Zero(), 0.002);
  EXPECT_LT(plant.qd_cmd().tail<3>().cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT(plant.qd_cmd().head<3>().cwiseAbs().maxCoeff(), 1e-3);
  plant.Advance(Eigen::Vector3d::Zero(), {0.05, 0.02, -0.03}, 0.002);
  EXPECT_LT(plant.qd_cmd().head<3>().cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT(plant.qd_cmd().tail<3>().cwiseAbs().maxCoeff(), 1e-3);
  // In a PWM run of the paper case, whenever one channel's pulse is off.
  ChannelCheck check(&plant);
  control::ExperimentOptions o = PwmRun();
  control::ExperimentHooks hooks;
  hooks.plant = [&](control::Modulation) { return &check; };
  const control::ExperimentResult r =
      control::RunExperiment(o, control::PaperInitialPose({10, 60, 100}, o.depth_m), hooks);
  EXPECT_NE(r.runs[0].result.status, control::RunStatus::kJointLimit) << r.runs[0].result.message;
  EXPECT_GT(check.v_off + check.w_off, 20);
  EXPECT_LT(check.max_leak, 1e-12);
}

// The gantry's camera frame at its flange (X_EC = I), the base placed so that the goal C*
// is reached with joint `joint` at `q` and the others at home.
RobotPlantOptions PlacedAtGoal(const robot::ArmModel& model, int joint, double q) {
  Eigen::VectorXd q_goal = model.home();
  q_goal[joint] = q;
  RobotPlantOptions po;
  po.X_EC = Pose::Identity();
  po.X_CsB = DefaultBasePlacement(model.X_BE(q_goal), po.X_EC, Pose::Identity());
  return po;
}

// One gain-tuned run of `plant` from X0.
control::RunResult RunGain(control::Plant* plant, const Pose& X0, double max_time_s) {
  control::ExperimentOptions o;
  o.modes = {control::Modulation::kGain};
  o.max_time_s = max_time_s;
  control::ExperimentHooks hooks;
  hooks.plant = [plant](control::Modulation) { return plant; };
  return control::RunExperiment(o, X0, hooks).runs[0].result;
}

TEST(RobotPlant, ARunIntoAJointLimitEndsJointLimit) {
  // The goal is placed with the gantry's x carriage 2 cm beyond its upper limit (1.2 m), the
  // start 10 cm before the goal along x: the run must stop at the limit.
  const auto model = Model("gantry-wrist");
  const RobotPlantOptions po = PlacedAtGoal(*model, 0, 1.22);
  RobotPlant plant(model, po);
  const Eigen::Vector3d x_B = po.X_CsB->rotation().col(0);  // B's x in C*
  const Pose X0(Eigen::Matrix3d::Identity(), -0.1 * x_B);
  const control::RunResult r = RunGain(&plant, X0, 5.0);
  EXPECT_EQ(r.status, control::RunStatus::kJointLimit) << r.message;
  EXPECT_NE(r.message.find("joint 1 (x)"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("upper limit 1.2"), std::string::npos) << r.message;
  EXPECT_NEAR(plant.arm().q()[0], 1.2, 1e-12);
}

// The spherical wrist's singularity (q5 = 0: joints 4 and 6 aligned, on every inverse
// kinematics branch of the gantry; the UR5e's IK would pick a shoulder branch away from it)
// at the goal: on the way the smallest singular value of ᶜV_e ᵉJ_e falls below
// singular_sigma and the run ends `singular`, saying when; with the check off the same run
// goes on (the damped least squares keeps the command finite) and records how close it came.
TEST(RobotPlant, ARunIntoTheWristSingularityEndsSingular) {
  const auto model = Model("gantry-wrist");
  RobotPlantOptions po = PlacedAtGoal(*model, 4, 0.0);
  const Pose X0 = Pose::FromTranslationThetaU({0.02, -0.01, 0.03}, {0.2, 0.1, 0.0});
  auto run = [&](double singular_sigma, double* sigma_min) {
    po.singular_sigma = singular_sigma;
    RobotPlant plant(model, po);
    const control::RunResult r = RunGain(&plant, X0, 8.0);
    for (const auto& [k, v] : r.plant_summary) {
      EXPECT_TRUE(std::isfinite(v)) << k;
      if (k == "robot_sigma_min") *sigma_min = v;
    }
    return r;
  };
  double smin_checked = 0.0, smin_free = 0.0;
  const control::RunResult stopped = run(1e-3, &smin_checked);
  EXPECT_EQ(stopped.status, control::RunStatus::kSingular) << stopped.message;
  EXPECT_NE(stopped.message.find("singular configuration at t = "), std::string::npos)
      << stopped.message;
  EXPECT_LT(smin_checked, 1e-3);
  const control::RunResult through = run(0.0, &smin_free);
  EXPECT_NE(through.status, control::RunStatus::kSingular) << through.message;
  EXPECT_LT(smin_free, 1e-3);
  EXPECT_TRUE(through.X_CsC_final.translation().allFinite());
}

TEST(RobotPlant, DeterministicAndPiecesNeedNotLineUpWithThePhysicsStep) {
  // The same command in pieces of 0.3 ms and 0.7 ms against one piece: the mean twist
  // over each physics step is the same, so the poses agree to round-off.
  RobotPlantOptions po;
  auto run = [&](const std::vector<double>& pieces) {
    RobotPlant p(Model("ur5e"), po);
    p.Reset(control::PaperInitialPose({10, 10, 30}, 0.5));
    for (int k = 0; k < 50; ++k) {
      for (double tau : pieces) p.Advance({0.01, 0.0, -0.01}, {0.02, 0.01, 0.0}, tau);
    }
    return p.X_CsC();
  };
  const Pose a = run({0.001}), b = run({0.0003, 0.0007}), c = run({0.001});
  EXPECT_LT((a.translation() - b.translation()).norm(), 1e-12);
  EXPECT_EQ(a.translation(), c.translation());
  EXPECT_EQ(a.rotation(), c.rotation());
}

using Stuck = Eigen::Array<bool, Eigen::Dynamic, 1>;

Stuck StuckOf(std::initializer_list<bool> b) {
  Stuck s(static_cast<Eigen::Index>(b.size()));
  int i = 0;
  for (bool x : b) s[i++] = x;
  return s;
}

// True stick and stick-slip events on a sequence whose answer is known: joint 1 sticks for
// 3 steps while commanded, breaks away, sticks again for 1 and breaks away (2 events); joint
// 2 is in the stick set but never commanded (nothing), and slow (not stuck) for 2 steps.
TEST(StickAccount, CountsTrueStickAndBreakawaysWhileCommanded) {
  StickAccount a;
  a.Reset(2);
  const double h = 0.25, thr = 1e-3;
  const Eigen::Vector2d cmd1(0.1, 0.0), cmd12(0.1, 0.1);
  struct Step {
    Stuck stuck;
    Eigen::Vector2d qd, cmd;
  };
  const std::vector<Step> steps = {
      {StuckOf({true, true}), {0.0, 0.0}, cmd1},     {StuckOf({true, true}), {0.0, 0.0}, cmd1},
      {StuckOf({true, false}), {0.0, 0.0}, cmd1},    {StuckOf({false, false}), {0.05, 0.0}, cmd1},
      {StuckOf({true, false}), {0.0, 0.0}, cmd1},    {StuckOf({false, false}), {0.1, 0.0}, cmd1},
      {StuckOf({false, false}), {0.1, 5e-4}, cmd12}, {StuckOf({false, false}), {0.1, 0.2}, cmd12},
      {StuckOf({false, false}), {0.1, -5e-4}, cmd12}};
  for (const Step& s : steps) a.Add(s.stuck, s.qd, s.cmd, thr, h);
  EXPECT_EQ(a.stuck_s[0], 4 * h);
  EXPECT_EQ(a.stuck_s[1], 0.0);
  EXPECT_EQ(a.stick_slip[0], 2);
  EXPECT_EQ(a.stick_slip[1], 0);  // joint 2 left the stick set while not commanded
  EXPECT_EQ(a.any_stuck_s, 4 * h);
  // Slow: joint 1 at 0 while commanded in 4 steps, joint 2 below 1 mrad/s in 2 (its stuck
  // steps were not commanded).
  EXPECT_EQ(a.slow_s, 6 * h);
}

// A joint with no friction never sticks, though it crosses slow speeds: UR5e PWM at
// friction 0 (the old "time stuck", now robot_time_slow_s, read 1.08 s on this case).
TEST(RobotPlant, NoFrictionNoStickButSlowCrossings) {
  RobotPlantOptions po;
  po.arm.friction_scale = 0.0;
  RobotPlant plant(Model("ur5e"), po);
  control::ExperimentOptions o = PwmRun();
  o.max_time_s = 12.0;
  control::ExperimentHooks h;
  h.plant = [&](control::Modulation) { return &plant; };
  control::RunExperiment(o, control::PaperInitialPose({10, 10, 30}, o.depth_m), h);
  double slow = -1.0;
  for (const auto& [key, value] : plant.SummaryFields()) {
    if (key.starts_with("robot_time_stuck_s") || key.starts_with("robot_stick_slip_events")) {
      EXPECT_EQ(value, 0.0) << key;
    }
    if (key == "robot_time_slow_s") slow = value;
  }
  EXPECT_GT(slow, 0.5);
}

// A case whose answer is known: the gantry's x axis (horizontal, so no gravity load) at rest,
// no drive torque, an external force rising at r: the joint sticks exactly for the steps with
// r·t_k <= F_s (t_k = k h at the start of step k) and then breaks away once, for good (the
// force keeps rising past the Coulomb level): one stick-slip event, stuck for 101 steps.
TEST(StickAccount, ABreakawayFromRestIsOneEventAfterTheAnalyticStickTime) {
  const std::shared_ptr<const robot::ArmModel> model = Model("gantry-wrist");
  robot::ArmOptions ao;
  ao.drive = robot::DriveMode::kOff;
  robot::Arm arm(model, ao, model->home());
  const double h = model->physics_step(), Fs = model->joints()[0].friction.breakaway;
  const double r = Fs / (100.5 * h);  // N/s: k = 100 holds, k = 101 breaks away
  arm.SetExternalForce([r](double t, const Eigen::VectorXd&, const Eigen::VectorXd&,
                           Eigen::VectorXd* tau) { (*tau)[0] = r * t; });
  StickAccount a;
  a.Reset(model->dof());
  Eigen::VectorXd cmd = Eigen::VectorXd::Zero(model->dof());
  cmd[0] = 0.05;  // "commanded to move" for the accounting
  for (int k = 0; k < 400; ++k) {
    const robot::ArmStepReport& rep = arm.Step(cmd, h);
    ASSERT_EQ(rep.fault, robot::ArmFault::kNone);
    a.Add(rep.stuck, rep.qd, cmd, 1e-3, h);
  }
  EXPECT_EQ(a.stick_slip[0], 1);
  EXPECT_NEAR(a.stuck_s[0], 101 * h, 1e-12);
  EXPECT_GT(arm.qd()[0], 0.0);
  EXPECT_EQ(a.stick_slip.tail(5).sum(), 0);  // not commanded
}

// The binary on robot scenarios.
std::string Bin() { return PULSEVS_BINARY; }
fs::path Tmp() { return test::TempDir("robot_plant_test"); }

// The UR5e of robot-ur5e.yaml (offset mount, PI drives, friction, joint-speed limits) on
// (10, 60, 100): its features leave the default camera's image without a visibility
// constraint, and keep the margin with each strategy, the arm's dynamics filtering the command.
TEST(RobotScenario, AVisibilityStrategyKeepsTheArmsCameraOnTheTarget) {
  const std::string path = std::string(PULSEVS_SOURCE_DIR) + "/assets/scenarios/robot-ur5e.yaml";
  for (const char* strategy : {"none", "switched", "hybrid", "barrier"}) {
    RunRequest req;
    req.scenario = LoadScenario(path, {{"control.visibility", strategy},
                                       {"control.visibility_camera", "default-640x480"},
                                       {"modes", "[pwm]"}});
    req.traces = false;
    const RunOutcome out = RunScenario(req);
    const control::RunResult& r = out.experiment.runs.at(0).result;
    if (std::string(strategy) == "none") {
      EXPECT_LT(r.min_border_px, 0.0);
      continue;
    }
    EXPECT_EQ(r.status, control::RunStatus::kConverged) << strategy << ": " << r.message;
    EXPECT_GT(r.min_border_px, req.scenario.options.visibility.margin_px - 1.0) << strategy;
    EXPECT_GT(r.visibility_active_ticks, 0) << strategy;
  }
}

TEST(RobotScenario, RunWritesRobotColumnsAndFieldsWithoutNaN) {
  const std::string out = (Tmp() / "ur5e").string();
  std::string log;
  const std::string scenario =
      std::string(PULSEVS_SOURCE_DIR) + "/assets/scenarios/robot-ur5e.yaml";
  ASSERT_EQ(test::Shell(Bin() + " run " + scenario + " --no-timing --out " + out, Tmp(), &log), 0)
      << log;
  for (const char* mode : {"gain", "pwm", "pfm"}) {
    const std::string csv = test::ReadFile(out + "/trace_" + mode + ".csv");
    ASSERT_FALSE(csv.empty()) << mode;
    const std::string header = csv.substr(0, csv.find('\n'));
    EXPECT_NE(header.find(",q_1,"), std::string::npos) << header;
    EXPECT_NE(header.find(",qd_cmd_6,"), std::string::npos) << header;
    EXPECT_TRUE(header.ends_with(",tau_6")) << header;
    EXPECT_EQ(csv.find("nan"), std::string::npos) << mode;
    EXPECT_EQ(csv.find("inf"), std::string::npos) << mode;
  }
  const std::string summary = test::ReadFile(out + "/summary.json");
  for (const char* key : {"\"robot\"", "\"X_EC\"", "\"robot_tau_rms\"", "\"robot_time_stuck_s\"",
                          "\"free_flying_epsilon_table\"", "\"epsilon_table_ratio\"",
                          "\"convergence_time_translation_s\"", "\"robot_tau_squared_dt\"",
                          "\"tail_translation_ptp_m\"", "\"tail_rotation_peaks\""}) {
    EXPECT_NE(summary.find(key), std::string::npos) << key;
  }
  EXPECT_EQ(summary.find("nan"), std::string::npos);
}

// The robot in the loop through rendered images: the renderer draws the arm's true camera
// pose, the estimate drives eq. 22; frames and robot columns are written, nothing NaN.
TEST(RobotScenario, RunsThroughRenderedImages) {
  const std::string scenario = test::WriteFile(
      Tmp(), "robot_vision.yaml",
      "initial: {paper_case: [10, 10, 180]}\n"
      "modes: [gain, pwm]\n"
      "run: {max_time_s: 1.0}\n"
      "robot: {model: gantry-wrist, camera_at_flange: true}\n"
      "vision: {target: paper-dots, camera: default-640x480, noise_sigma: 2.0, seed: 3}\n");
  const std::string out = (Tmp() / "robot_vision").string();
  std::string log;
  ASSERT_EQ(test::Shell(Bin() + " run " + scenario + " --no-timing --out " + out, Tmp(), &log), 0)
      << log;
  for (const char* mode : {"gain", "pwm"}) {
    const std::string trace = test::ReadFile(out + "/trace_" + mode + ".csv");
    const std::string frames = test::ReadFile(out + "/frames_" + mode + ".csv");
    EXPECT_NE(trace.substr(0, trace.find('\n')).find(",est_tx,"), std::string::npos);
    EXPECT_NE(trace.substr(0, trace.find('\n')).find(",qd_cmd_1,"), std::string::npos);
    EXPECT_GE(std::count(frames.begin(), frames.end(), '\n'), 25) << mode;  // 1 s at 25 Hz
    for (const std::string* f : {&trace, &frames}) {
      EXPECT_EQ(f->find("nan"), std::string::npos) << mode;
      EXPECT_EQ(f->find("inf"), std::string::npos) << mode;
    }
  }
  const std::string summary = test::ReadFile(out + "/summary.json");
  EXPECT_NE(summary.find("\"epsilon_table_estimated\""), std::string::npos);
  EXPECT_NE(summary.find("\"free_flying_epsilon_table\""), std::string::npos);
  EXPECT_EQ(summary.find("null"), std::string::npos);
}

TEST(RobotScenario, BadRobotSectionExitsTwoNamingFileAndKey) {
  struct Case {
    const char* section;
    const char* key;
  };
  for (const Case& c :
       {Case{"{model: ur5e, jacobian_refresh: sometimes}", "robot.jacobian_refresh"},
        Case{"{model: ur5e, frction_scale: 1}", "robot.frction_scale"},
        Case{"{model: no-such-robot}", "robot.model"}, Case{"{X_EC: [0, 0, 0.1]}", "robot.X_EC"},
        Case{"{drive: {mode: magic}}", "robot.drive.mode"},
        Case{"{physics_step: -1}", "robot.physics_step"}}) {
    const std::string path = test::WriteFile(
        Tmp(), "bad.yaml",
        std::string("initial: {paper_case: [10, 10, 30]}\nrobot: ") + c.section + "\n");
    std::string out, err;
    EXPECT_EQ(test::Shell(Bin() + " run " + path + " --no-timing --out " + (Tmp() / "bad").string(),
                          Tmp(), &out, &err),
              2)
        << c.section;
    EXPECT_NE(err.find(path + ": " + c.key), std::string::npos) << err;
    EXPECT_FALSE(fs::exists(Tmp() / "bad" / "summary.json"));
  }
}

// Work bounds checked when the scenario is read, before anything runs: MuJoCo steps per tick
// and in all (a tiny step used to turn one tick into billions of steps); and a refusal only
// a run can make (the start out of the arm's reach) names the scenario file and the key.
TEST(RobotScenario, PhysicsStepsAndReachAreRefusedNamingFileAndKey) {
  struct Case {
    const char* text;
    const char* expected;
  };
  for (const Case& c : {
           Case{"robot: {physics_step: 1.0e-7}\n",
                ": robot.physics_step: a step of 1e-07 s is 20000 MuJoCo steps a control tick"},
           Case{"robot: {physics_step: 1.0e-5}\nrun: {max_time_s: 100000}\n",
                ": robot.physics_step: a step of 1e-05 s over 5e+07 ticks in 3 modes is 3e+10"},
           Case{"robot: {model: ur5e, base: [5, 0, 0, 0, 0, 0]}\n",
                ": initial pose with robot.base: out of reach of the ur5e"},
       }) {
    const std::string path = test::WriteFile(
        Tmp(), "bound.yaml", std::string("initial: {paper_case: [10, 10, 30]}\n") + c.text);
    std::string out, err;
    EXPECT_EQ(
        test::Shell(Bin() + " run " + path + " --no-timing --out " + (Tmp() / "bound").string(),
                    Tmp(), &out, &err),
        2)
        << c.text;
    EXPECT_NE(err.find(path + c.expected), std::string::npos) << err;
    EXPECT_FALSE(fs::exists(Tmp() / "bound" / "summary.json"));
  }
}

// The UR5e with its joints elastic (robot.elastic_joints), stiffness scaled.
std::shared_ptr<const robot::ArmModel> ElasticUr5e(double stiffness_scale) {
  RobotSection s;
  s.model_path = RobotYaml("ur5e");
  s.elastic_joints = true;
  s.stiffness_scale = stiffness_scale;
  return robot::ArmModel::Load(DescriptionFor(s));
}

// The joint angles after holding still (q̇_cmd = 0) for `seconds` from home, PI drives with
// gravity compensation, no friction.
Eigen::VectorXd HeldStill(std::shared_ptr<const robot::ArmModel> model, double seconds) {
  robot::ArmOptions o;
  o.friction_scale = 0.0;
  robot::Arm arm(model, o, model->home());
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model->dof());
  for (double t = 0.0; t < seconds; t += 0.002) arm.Step(zero, 0.002);
  return arm.q();
}

TEST(ElasticArm, StartsInEquilibriumAgainstGravity) {
  // Each motor starts twisted by g(q0)/K from its link: held still, the links stay where they
  // start. (Started untwisted, the links sag by g/K, about 1e-3 rad, and ring.)
  const auto model = ElasticUr5e(1.0);
  for (int i = 0; i < model->dof(); ++i) {  // joints 1–3 elastic, the wrists rigid (robot.yaml)
    const robot::JointSpec& j = model->joints()[i];
    EXPECT_EQ(j.elastic.Elastic(), i < 3) << j.name;
    if (i < 3) {
      EXPECT_EQ(j.armature, 0.0);  // the rotor's inertia is on the motor side
    }
  }
  const Eigen::VectorXd q = HeldStill(model, 0.5);
  EXPECT_LT((q - model->home()).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(ElasticArm, ApproachesTheRigidArmAsTheJointsStiffen) {
  // The same joint-velocity command on the rigid arm and on elastic arms 1x and 4x as stiff:
  // the links' deviation from the rigid arm's falls as the stiffness rises (a compliance
  // effect: about 1/K once the modes are well above the drive's bandwidth).
  const auto rigid = Model("ur5e");
  auto run = [](std::shared_ptr<const robot::ArmModel> model) {
    robot::ArmOptions o;
    o.friction_scale = 0.0;
    robot::Arm arm(model, o, model->home());
    Eigen::VectorXd cmd = Eigen::VectorXd::Zero(model->dof());
    cmd << 0.3, -0.2, 0.4, 0.5, -0.5, 0.6;
    for (int k = 0; k < 100; ++k) arm.Step(cmd, 0.002);
    return Eigen::VectorXd(arm.q());
  };
  const Eigen::VectorXd q_rigid = run(rigid);
  const double d1 = (run(ElasticUr5e(1.0)) - q_rigid).norm();
  const double d4 = (run(ElasticUr5e(4.0)) - q_rigid).norm();
  EXPECT_GT(d1, 0.0);
  EXPECT_LT(d4, 0.5 * d1) << d1 << " " << d4;
}

TEST(ElasticArm, RefusedWhereRobotYamlHasNoElasticityOrTheStepCannotResolveIt) {
  struct Case {
    const char* section;
    const char* expected;
  };
  for (const Case& c : {
           Case{"{model: gantry-wrist, elastic_joints: true}",
                ": robot.elastic_joints: "},  // (robot.yaml gives no joint elasticity)
           Case{"{model: ur5e, elastic_joints: true, stiffness_scale: 50}",
                ": robot.stiffness_scale: joint 'shoulder_pan' rings at up to"},
       }) {
    const std::string path = test::WriteFile(
        Tmp(), "elastic.yaml",
        std::string("initial: {paper_case: [10, 10, 30]}\nrobot: ") + c.section + "\n");
    std::string out, err;
    EXPECT_EQ(
        test::Shell(Bin() + " run " + path + " --no-timing --out " + (Tmp() / "elastic").string(),
                    Tmp(), &out, &err),
        2)
        << c.section;
    EXPECT_NE(err.find(path + c.expected), std::string::npos) << err;
  }
}

TEST(RobotScenario, SweepOfARobotStudyIsByteIdenticalForOneAndTwoJobs) {
  const std::string study = test::WriteFile(
      Tmp(), "study.yaml",
      "base: " + std::string(PULSEVS_SOURCE_DIR) +
          "/assets/scenarios/robot-gantry.yaml\n"
          "grid:\n  cases: [[10, 10, 30], [10, 30, 60]]\n  modes: [gain, pwm]\nmax_time_s: 0.5\n");
  std::string log;
  const std::string a = (Tmp() / "sweep1").string(), b = (Tmp() / "sweep2").string();
  ASSERT_EQ(test::Shell(Bin() + " sweep " + study + " --out " + a + " --jobs 1", Tmp(), &log), 0)
      << log;
  ASSERT_EQ(test::Shell(Bin() + " sweep " + study + " --out " + b + " --jobs 2", Tmp(), &log), 0)
      << log;
  const std::string ra = test::ReadFile(a + "/results.csv");
  EXPECT_FALSE(ra.empty());
  EXPECT_EQ(ra, test::ReadFile(b + "/results.csv"));
}

}  // namespace
}  // namespace pulsevs::sim
