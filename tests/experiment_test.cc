// The paper's Tables 1-2 with the ideal pose (method spec §7).
#include "control/experiment.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "control/pbvs.h"
#include "core/camera.h"
#include "core/target.h"

namespace pulsevs::control {
namespace {

// Independent computation of the ratio column: the initial error norms from the geometry
// (the camera turns about the target centre at distance D, so ‖t‖ = 2 D sin(α/2) with α the
// angle between the optical axes; ‖θu‖ from the trace), eq. 15-16, nearest 1/20.
double IndependentRatio(const PaperCase& c) {
  const double d2r = M_PI / 180.0, D = 0.5, lambda = 1.0, ts = 0.002, eN = 1e-3;
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(std::hypot(c.phi_xf_deg, c.phi_yf_deg) * d2r,
                        Eigen::Vector3d(c.phi_xf_deg, c.phi_yf_deg, 0).normalized())
          .toRotationMatrix() *
      Eigen::AngleAxisd(c.phi_z_deg * d2r, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const double alpha = std::acos(std::clamp(R(2, 2), -1.0, 1.0));
  const double e_v = 2.0 * D * std::sin(alpha / 2.0);
  const double e_w = std::acos(std::clamp((R.trace() - 1.0) / 2.0, -1.0, 1.0));
  const double e_max = std::max(e_v, e_w), e_min = std::min(e_v, e_w);
  const double N = std::ceil(std::log(eN / e_max) / std::log(1.0 - lambda * ts));
  const double w = (1.0 - std::pow(eN / e_min, 1.0 / N)) / (lambda * ts);
  const double d = std::round(w * 20.0) / 20.0;
  return e_v >= e_w ? 1.0 / d : d;
}

std::vector<ExperimentResult> Table() {
  ExperimentOptions o;
  o.modes = {Modulation::kPwm, Modulation::kPfm};
  std::vector<ExperimentResult> out;
  for (const PaperCase& c : PaperTableCases()) {
    out.push_back(RunExperiment(o, PaperInitialPose(c, 0.5)));
  }
  return out;
}

const std::vector<ExperimentResult>& CachedTable() {
  static const std::vector<ExperimentResult> t = Table();
  return t;
}

TEST(PaperTables, RatioColumnForAllCases) {
  const std::vector<PaperCase> cases = PaperTableCases();
  ASSERT_EQ(cases.size(), 12u);
  for (std::size_t i = 0; i < cases.size(); ++i) {
    EXPECT_NEAR(CachedTable()[i].tuning.ratio(), IndependentRatio(cases[i]), 1e-12)
        << cases[i].phi_xf_deg << "," << cases[i].phi_yf_deg << "," << cases[i].phi_z_deg;
  }
  // The published (10,10) ratios.
  EXPECT_DOUBLE_EQ(CachedTable()[0].tuning.ratio(), 0.75);
  EXPECT_DOUBLE_EQ(CachedTable()[1].tuning.ratio(), 0.65);
  EXPECT_DOUBLE_EQ(CachedTable()[2].tuning.ratio(), 0.60);
}

TEST(PaperTables, PublishedTenTenRowsWithinTwelvePercent) {
  struct Row {
    double eps_pwm, del_pwm, eps_pfm, del_pfm;
  };
  const Row published[3] = {{4.1e-3, 1.8e-3, 5.9e-5, 1.03e-5},
                            {7.3e-3, 2.2e-3, 23.3e-5, 5.20e-5},
                            {12.9e-3, 4.3e-3, 45.4e-5, 11.33e-5}};
  for (int i = 0; i < 3; ++i) {
    const ExperimentResult& r = CachedTable()[i];
    const RippleIndices& pwm = r.Find(Modulation::kPwm)->ripple_table;
    const RippleIndices& pfm = r.Find(Modulation::kPfm)->ripple_table;
    auto rel = [](double ours, double theirs) { return std::abs(ours / theirs - 1.0); };
    EXPECT_LT(rel(pwm.epsilon, published[i].eps_pwm), 0.12) << i;
    if (i != 2) {  // Δ_PWM at 180°: the spec §7 note (2.35 vs a published 4.3)
      EXPECT_LT(rel(pwm.delta, published[i].del_pwm), 0.12) << i;
    }
    EXPECT_LT(rel(pfm.epsilon, published[i].eps_pfm), 0.12) << i;
    EXPECT_LT(rel(pfm.delta, published[i].del_pfm), 0.12) << i;
  }
}

TEST(PaperTables, QualitativeClaimsHold) {
  const auto& t = CachedTable();
  auto idx = [&](Modulation m, std::size_t i) { return t[i].Find(m)->ripple_table; };
  for (Modulation m : {Modulation::kPwm, Modulation::kPfm}) {
    for (std::size_t plane = 0; plane < 4; ++plane) {
      for (std::size_t z = 0; z + 1 < 3; ++z) {  // grows with φ_Z
        EXPECT_LT(idx(m, 3 * plane + z).epsilon, idx(m, 3 * plane + z + 1).epsilon);
        EXPECT_LT(idx(m, 3 * plane + z).delta, idx(m, 3 * plane + z + 1).delta);
      }
    }
    for (std::size_t z = 0; z < 3; ++z) {  // grows with the plane tilt: (10,10) < (60,10) < (60,60)
      EXPECT_LT(idx(m, z).epsilon, idx(m, 3 + z).epsilon);
      EXPECT_LT(idx(m, 3 + z).epsilon, idx(m, 9 + z).epsilon);
      EXPECT_LT(idx(m, z).delta, idx(m, 3 + z).delta);
      EXPECT_LT(idx(m, 3 + z).delta, idx(m, 9 + z).delta);
    }
  }
  for (std::size_t i = 0; i < t.size(); ++i) {  // PWM exceeds PFM by 1 to 2 orders
    const double re = idx(Modulation::kPwm, i).epsilon / idx(Modulation::kPfm, i).epsilon;
    const double rd = idx(Modulation::kPwm, i).delta / idx(Modulation::kPfm, i).delta;
    EXPECT_GT(re, 10.0) << i;
    EXPECT_LT(re, 1000.0) << i;
    EXPECT_GT(rd, 10.0) << i;
    EXPECT_LT(rd, 1000.0) << i;
  }
  for (std::size_t z = 0; z < 3; ++z) {  // (60,10) and (10,60) give the same figures
    for (Modulation m : {Modulation::kPwm, Modulation::kPfm}) {
      EXPECT_NEAR(idx(m, 3 + z).epsilon / idx(m, 6 + z).epsilon, 1.0, 1e-3);
      EXPECT_NEAR(idx(m, 3 + z).delta / idx(m, 6 + z).delta, 1.0, 1e-3);
    }
  }
}

TEST(PaperTables, RunLengthIsExactlyN) {
  for (const ExperimentResult& r : CachedTable()) {
    EXPECT_EQ(r.run_ticks, r.tuning.n_ticks);
    for (const ModeRun& m : r.runs) EXPECT_EQ(m.result.ticks, r.tuning.n_ticks);
  }
}

TEST(PaperTables, LiteralConventionSamplesEveryTick) {
  const ExperimentResult& r = CachedTable()[0];
  const ModeRun* pfm = r.Find(Modulation::kPfm);
  EXPECT_EQ(pfm->ripple_literal.samples, r.run_ticks);
  // Table convention: n samples per vision period (n = 15 pulses at duty 0.75).
  EXPECT_NEAR(pfm->ripple_table.samples, 15.0 * r.run_ticks / 20.0, 15.0);
  // ε_literal = mean; ε_table divides by the periods: ε_table > Δ_table as published.
  EXPECT_LE(pfm->ripple_literal.epsilon, pfm->ripple_literal.delta);
  EXPECT_GT(pfm->ripple_table.epsilon, pfm->ripple_table.delta);
}

TEST(PaperInitialPose, KeepsTheTargetCentreOnTheOpticalAxis) {
  for (const PaperCase& c : PaperTableCases()) {
    const Pose X = PaperInitialPose(c, 0.5);
    const Eigen::Vector3d centre_C = X.inverse() * Eigen::Vector3d(0, 0, 0.5);
    EXPECT_LT((centre_C - Eigen::Vector3d(0, 0, 0.5)).norm(), 1e-15);
    if (c.phi_z_deg == 180.0) {
      EXPECT_NEAR(X.ThetaU().norm(), M_PI, 1e-7);
    }
  }
}

TEST(Experiment, RunLengthInTicksIsBounded) {
  // ts = tbar = 1 µs over 1000 s would be 1e9 ticks: refused before any int holds it.
  ExperimentOptions o;
  o.time.ts = o.time.tbar = 1e-6;
  o.max_time_s = 1000.0;
  EXPECT_NE(o.Validate().find("max_time_s / ts = 1e+09 ticks, more than the 1e+08"),
            std::string::npos)
      << o.Validate();
  o.max_time_s = 10.0;
  EXPECT_EQ(o.Validate(), "");
}

// The camera's twist above 1/(2 T̄): PWM's pulses put it there, the gain-tuned run with a
// pose every tick moves smoothly (an exponential decay), and the band is only measured
// when asked for.
TEST(Experiment, CameraBandRmsSeesThePulses) {
  ExperimentOptions o;
  o.modes = {Modulation::kGain, Modulation::kPwm};
  const Pose X0 = PaperInitialPose({10, 10, 30}, 0.5);
  const ExperimentResult off = RunExperiment(o, X0);
  EXPECT_EQ(off.Find(Modulation::kPwm)->result.camera_band_rms_v, -1.0);
  o.measure_camera_band = true;
  o.refresh = PoseRefresh::kEveryTick;
  const ExperimentResult r = RunExperiment(o, X0);
  const RunResult& gain = r.Find(Modulation::kGain)->result;
  const RunResult& pwm = r.Find(Modulation::kPwm)->result;
  ASSERT_LT(r.Find(Modulation::kPwm)->duty_v, 1.0);  // translation is pulsed in this case
  EXPECT_GT(pwm.camera_band_rms_v, 100.0 * gain.camera_band_rms_v);
  EXPECT_GE(gain.camera_band_rms_v, 0.0);
  // The pulses' size: the pulse height minus its mean, of the order of the initial speed.
  const double v0 = X0.translation().norm() * o.lambda;
  EXPECT_GT(pwm.camera_band_rms_v, 0.01 * v0);
  EXPECT_LT(pwm.camera_band_rms_v, v0);
}

// A 3 x 2 grid of points on a 0.2 x 0.1 plate: half-turn symmetric.
PlanarTarget HalfTurnGrid() {
  PlanarTarget t;
  for (double y : {-0.025, 0.025}) {
    for (double x : {-0.05, 0.0, 0.05}) {
      t.features.push_back({Eigen::Vector3d(x, y, 0.0), FeatureKind::kDisc, 0.005});
    }
  }
  t.plate_width_m = 0.2;
  t.plate_height_m = 0.1;
  t.symmetries = FindSymmetries(t);
  return t;
}

// The goal's twin X_C*T · S · X_C*T⁻¹ sees the plate turned by S: every feature's image is
// another's image at the goal (features[map[i]] = S · features[i], and S⁻¹ = S for the
// half-turn); the initial pose's twin G · X_C*C0 (ModeRun::initial_twins) sees what X_C*C0
// sees. At X_C*T = (I, (0, 0, D)) the goal's twin is the half-turn about the optical axis.
TEST(Experiment, GoalAndInitialTwinsSeeTheSameImages) {
  const PlanarTarget t = HalfTurnGrid();
  ASSERT_EQ(t.symmetries.size(), 1u);
  ExperimentOptions o;
  o.points_T = t.Points();
  o.plate_symmetries = t.SymmetryPoses();
  o.modes = {Modulation::kGain};
  const std::vector<Pose> twins = o.GoalTwins();
  ASSERT_EQ(twins.size(), 1u);
  EXPECT_LT(twins[0].translation().norm(), 1e-15);
  EXPECT_NEAR(std::abs(twins[0].ThetaU().z()), M_PI, 1e-12);
  const Pose X_CsT = o.X_CsT();
  const auto image = [&](const Pose& X_CsC, int i) {
    return ProjectNormalized(X_CsC.inverse() * X_CsT * t.features[i].p_TF_T);
  };
  const Pose X0 = PaperInitialPose({10, 10, 180}, o.depth_m);
  const ExperimentResult r = RunExperiment(o, X0);
  ASSERT_EQ(r.runs[0].initial_twins.size(), 1u);
  ASSERT_EQ(r.runs[0].goal_twins.size(), 1u);
  const Pose X0_twin = r.runs[0].initial_twins[0];
  EXPECT_GT(ErrorNormsOf(X0_twin.inverse() * X0).rotation_rad, 3.0);  // a different pose
  // (10, 10, 0)'s neighbourhood:
  EXPECT_LT(ErrorNormsOf(X0_twin).rotation_rad, 0.3);
  const std::vector<int>& map = t.symmetries[0].feature_map;
  for (int i = 0; i < static_cast<int>(map.size()); ++i) {
    EXPECT_LT((image(twins[0], i) - image(Pose(), map[i])).norm(), 1e-12) << i;
    EXPECT_LT((image(X0_twin, i) - image(X0, map[i])).norm(), 1e-12) << i;
  }
}

// The estimate a symmetric target gives when assigned the other way round: G · X (the same
// image, features swapped).
class TwinSource final : public PoseSource {
 public:
  explicit TwinSource(const Pose& G) : G_(G) {}
  Measurement Measure(double t, const Pose& X) override { return {t, true, G_ * X, 0}; }

 private:
  Pose G_;
};

// Servoed on the twin's estimate the camera ends at the goal's twin: time_limit with the true
// error at π, unless the twin is a goal (ServoOptions::goal_twins): then converged, and
// RunResult::twin_reached says it was the twin.
TEST(Experiment, AServoOnTheTwinEstimateConvergesToTheGoalsTwin) {
  ExperimentOptions eo;
  eo.plate_symmetries = HalfTurnGrid().SymmetryPoses();
  const Pose G = eo.GoalTwins().at(0);
  const std::vector<Eigen::Vector3d> points_Cs = {
      {-0.05, -0.05, 0.5}, {0.05, -0.05, 0.5}, {0.05, 0.05, 0.5}, {-0.05, 0.05, 0.5}};
  const ChannelSchedule s(Modulation::kGain, 1.0, 20, 20, 0.002);
  ServoOptions so;
  so.max_ticks = 4000;
  so.converge_threshold = 2e-3;
  const Pose X0 = PaperInitialPose({10, 10, 180}, 0.5);
  TwinSource twin(G);
  const RunResult plain = RunServo(X0, s, s, points_Cs, so, &twin);
  EXPECT_EQ(plain.status, RunStatus::kTimeLimit);
  EXPECT_NEAR(ErrorNormsOf(plain.X_CsC_final).rotation_rad, M_PI, 2e-3);
  EXPECT_EQ(plain.twin_reached, 0);
  so.goal_twins = {G};
  const RunResult with = RunServo(X0, s, s, points_Cs, so, &twin);
  EXPECT_EQ(with.status, RunStatus::kConverged);
  EXPECT_EQ(with.twin_reached, 1);
  EXPECT_GT(with.convergence_time_s, 0.0);
  EXPECT_LT(ErrorNormsOf(G.inverse() * with.X_CsC_final).rotation_rad, 2e-3);
  IdealPoseSource ideal;  // the true estimate: the goal itself
  const RunResult goal = RunServo(X0, s, s, points_Cs, so, &ideal);
  EXPECT_EQ(goal.status, RunStatus::kConverged);
  EXPECT_EQ(goal.twin_reached, 0);
}

}  // namespace
}  // namespace pulsevs::control
