// Keeping the target in view (control/visibility.h): the QP against enumeration, each
// strategy's defining property on one command, and the loop with the ideal pose on the paper
// cases that leave the default camera's image.
#include "control/visibility.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "control/experiment.h"
#include "control/pbvs.h"
#include "core/error.h"

namespace pulsevs::control {
namespace {

using Vector6 = Eigen::Matrix<double, 6, 1>;

// The projection by enumeration: every subset of at most `dim` constraints held as
// equalities, kept when feasible with non-negative multipliers; the nearest such point.
Eigen::VectorXd ProjectByEnumeration(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                                     const Eigen::VectorXd& z0) {
  const int m = static_cast<int>(A.rows()), n = static_cast<int>(A.cols());
  Eigen::VectorXd best;
  double best_d = std::numeric_limits<double>::infinity();
  for (int mask = 0; mask < (1 << m); ++mask) {
    std::vector<int> rows;
    for (int i = 0; i < m; ++i) {
      if (mask & (1 << i)) rows.push_back(i);
    }
    if (static_cast<int>(rows.size()) > n) continue;
    Eigen::VectorXd z = z0;
    if (!rows.empty()) {
      Eigen::MatrixXd As(rows.size(), n);
      Eigen::VectorXd bs(rows.size());
      for (std::size_t k = 0; k < rows.size(); ++k) {
        As.row(k) = A.row(rows[k]);
        bs(k) = b(rows[k]);
      }
      const Eigen::MatrixXd G = As * As.transpose();
      if (std::abs(G.determinant()) < 1e-10) continue;
      const Eigen::VectorXd mu = G.inverse() * (bs - As * z0);
      if (mu.minCoeff() < -1e-12) continue;
      z = z0 + As.transpose() * mu;
    }
    if ((A * z - b).minCoeff() < -1e-9) continue;
    if ((z - z0).norm() < best_d) {
      best_d = (z - z0).norm();
      best = z;
    }
  }
  return best;
}

TEST(ProjectOntoPolyhedron, EqualsEnumerationOnRandomProblems) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n01;  // test data only: any draw will do
  int constrained = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int m = 2 + trial % 6, dim = 3;
    Eigen::MatrixXd A(m, dim);
    Eigen::VectorXd b(m), z0(dim);
    for (int i = 0; i < m; ++i) {
      for (int j = 0; j < dim; ++j) A(i, j) = n01(rng);
      b(i) = n01(rng) - 0.5;  // the origin is strictly feasible when b < 0 ...
    }
    b = b.cwiseMin(-0.05);  // ... so every problem is feasible
    for (int j = 0; j < dim; ++j) z0(j) = 3.0 * n01(rng);
    Eigen::VectorXd z;
    ASSERT_TRUE(ProjectOntoPolyhedron(A, b, z0, &z)) << trial;
    const Eigen::VectorXd expected = ProjectByEnumeration(A, b, z0);
    ASSERT_EQ(expected.size(), dim) << trial;
    EXPECT_LT((z - expected).norm(), 1e-9 * (1.0 + expected.norm())) << trial;
    if ((z - z0).norm() > 1e-9) ++constrained;
  }
  EXPECT_GT(constrained, 100);  // the cases exercise active constraints
}

TEST(ProjectOntoPolyhedron, ReportsInfeasible) {
  Eigen::MatrixXd A(2, 1);
  A << 1.0, -1.0;
  Eigen::VectorXd b(2), z0(1), z;
  b << 1.0, 1.0;  // z >= 1 and z <= -1
  z0 << 0.0;
  EXPECT_FALSE(ProjectOntoPolyhedron(A, b, z0, &z));
}

TEST(ThetaURate, IsTheRateOfThetaUUnderTheBodyAngularVelocity) {
  const Eigen::Vector3d w(0.3, -0.7, 0.4);
  for (const Eigen::Vector3d& tu :
       {Eigen::Vector3d(0.0, 0.0, M_PI / 2), Eigen::Vector3d(0.4, -1.1, 0.9),
        Eigen::Vector3d(1e-3, 2e-3, -1e-3), Eigen::Vector3d(2.5, 0.5, -1.0)}) {
    const Eigen::Matrix3d R = RotationFromThetaU(tu);
    const double h = 1e-6;
    const Eigen::Vector3d rate = (ThetaUFromRotation(R * RotationFromThetaU(h * w)) -
                                  ThetaUFromRotation(R * RotationFromThetaU(-h * w))) /
                                 (2.0 * h);
    EXPECT_LT((ThetaURate(tu) * w - rate).norm(), 1e-7) << tu.transpose();
    EXPECT_LT((ThetaURate(tu) * tu - tu).norm(), 1e-12);
  }
}

TEST(ImageWindow, IsTheImageLessTheMarginThroughTheIntrinsics) {
  const PinholeCamera cam = PinholeCamera::Default640x480();
  const ImageWindow w = ImageWindow::Of(cam, 30.0);
  EXPECT_DOUBLE_EQ(w.x_min, (-0.5 + 30.0 - 319.5) / 800.0);
  EXPECT_DOUBLE_EQ(w.x_max, (639.5 - 30.0 - 319.5) / 800.0);
  EXPECT_DOUBLE_EQ(w.y_min, (-0.5 + 30.0 - 239.5) / 800.0);
  EXPECT_DOUBLE_EQ(w.y_max, (479.5 - 30.0 - 239.5) / 800.0);
  EXPECT_DOUBLE_EQ(BorderDistancePx(cam, {10.0, 200.0}), 10.5);
  EXPECT_DOUBLE_EQ(BorderDistancePx(cam, {320.0, 470.0}), 9.5);
  EXPECT_LT(BorderDistancePx(cam, {-3.0, 200.0}), 0.0);
}

// The paper square seen from C*.
std::vector<Eigen::Vector3d> SquareCs() {
  ExperimentOptions o;
  std::vector<Eigen::Vector3d> out;
  for (const Eigen::Vector3d& p : o.PointsT()) out.push_back(o.X_CsT() * p);
  return out;
}

// The image points of the square from X_C*C.
std::vector<Eigen::Vector2d> Project(const Pose& X_CsC) {
  std::vector<Eigen::Vector2d> s;
  for (const Eigen::Vector3d& P : SquareCs()) {
    const Eigen::Vector3d p = X_CsC.rotation().transpose() * (P - X_CsC.translation());
    s.emplace_back(p.x() / p.z(), p.y() / p.z());
  }
  return s;
}

Vector6 Twist(const UnitCommand& u, double gv, double gw) {
  Vector6 xi;
  xi << gv * u.v_hat, gw * u.w_hat;
  return xi;
}

// The image points' velocities under the twist, by central differences of the exact motion.
std::vector<Eigen::Vector2d> ImageVelocity(const Pose& X, const Vector6& xi) {
  const double h = 1e-6;
  const std::vector<Eigen::Vector2d> a = Project(X * Pose::Exp(xi.head<3>(), xi.tail<3>(), -h));
  const std::vector<Eigen::Vector2d> b = Project(X * Pose::Exp(xi.head<3>(), xi.tail<3>(), h));
  std::vector<Eigen::Vector2d> v;
  for (std::size_t j = 0; j < a.size(); ++j) v.push_back((b[j] - a[j]) / (2.0 * h));
  return v;
}

VisibilityOptions Options(Visibility s) {
  VisibilityOptions o;
  o.strategy = s;
  return o;
}

// A pose whose left features sit 17.5 px inside the 30 px margin of the left border, and a
// command that moves the camera along +x (the features move left, out of the image).
Pose NearLeftBorder() { return Pose(Eigen::Matrix3d::Identity(), {0.12, 0.0, 0.0}); }
UnitCommand Outward() { return {{0.2, 0.0, 0.0}, {0.0, 0.0, 0.1}}; }

TEST(Barrier, MeetsEveryConstraintAndIsTheNearestTwistThatDoes) {
  const PinholeCamera cam = PinholeCamera::Default640x480();
  VisibilityOptions vo = Options(Visibility::kBarrier);
  VisibilityGuard guard(vo, cam, SquareCs(), {}, 1.0);
  const Pose X = NearLeftBorder();
  const UnitCommand u = Outward();
  const double gv = 0.6, gw = 1.0;
  const VisibilityGuard::Outcome out = guard.Constrain(X, u, gv, gw);
  ASSERT_TRUE(out.active);
  EXPECT_FALSE(out.infeasible);
  const ImageWindow& w = guard.window();
  const std::vector<Eigen::Vector2d> s = Project(X);
  const std::vector<Eigen::Vector2d> nominal = ImageVelocity(X, Twist(u, gv, gw));
  const std::vector<Eigen::Vector2d> v = ImageVelocity(X, Twist(out.command, gv, gw));
  double tightest = std::numeric_limits<double>::infinity();
  bool nominal_violates = false;
  for (std::size_t j = 0; j < s.size(); ++j) {
    // ḃ + γ b ≥ 0 on each side, ḃ the image velocity toward the inside.
    const double slack[4] = {
        v[j].x() + vo.rate * (s[j].x() - w.x_min), -v[j].x() + vo.rate * (w.x_max - s[j].x()),
        v[j].y() + vo.rate * (s[j].y() - w.y_min), -v[j].y() + vo.rate * (w.y_max - s[j].y())};
    for (double q : slack) {
      EXPECT_GT(q, -1e-6) << j;
      tightest = std::min(tightest, q);
    }
    if (nominal[j].x() + vo.rate * (s[j].x() - w.x_min) < -1e-3) nominal_violates = true;
  }
  EXPECT_TRUE(nominal_violates);
  EXPECT_NEAR(tightest, 0.0, 1e-5);  // the projection lies on the constraint it needed
  // The nearest such twist: any step from it toward the nominal one breaks a constraint.
  const Vector6 xi = Twist(out.command, gv, gw), xi0 = Twist(u, gv, gw);
  const std::vector<Eigen::Vector2d> v2 = ImageVelocity(X, xi + 1e-3 * (xi0 - xi));
  double least = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < s.size(); ++j) {
    least = std::min(least, v2[j].x() + vo.rate * (s[j].x() - w.x_min));
  }
  EXPECT_LT(least, 0.0);
}

// The same with discs of radius 9 mm: the outlines (the centre less r/Z) keep the constraint,
// by central differences of the exact motion (the radius' rate included).
TEST(Barrier, KeepsTheDiscsOutlinesByTheirOwnRate) {
  const PinholeCamera cam = PinholeCamera::Default640x480();
  VisibilityOptions vo = Options(Visibility::kBarrier);
  const double r = 0.009;
  VisibilityGuard guard(vo, cam, SquareCs(), {r, r, r, r}, 1.0);
  const Pose X = Pose(RotationFromThetaU({0.0, 0.2, 0.0}), {0.12, 0.0, -0.08});
  const UnitCommand u{{0.2, 0.0, 0.15}, {0.0, 0.1, 0.1}};  // toward the target and to the left
  const double gv = 0.6, gw = 1.0;
  const VisibilityGuard::Outcome out = guard.Constrain(X, u, gv, gw);
  ASSERT_TRUE(out.active);
  const Vector6 xi = Twist(out.command, gv, gw);
  // The left outline distance x − r/Z − x_min of each disc, along the motion.
  auto outline = [&](double tau) {
    const Pose Xt = X * Pose::Exp(xi.head<3>(), xi.tail<3>(), tau);
    std::vector<double> d;
    for (const Eigen::Vector3d& P : SquareCs()) {
      const Eigen::Vector3d p = Xt.rotation().transpose() * (P - Xt.translation());
      d.push_back(p.x() / p.z() - r / p.z() - guard.window().x_min);
    }
    return d;
  };
  const double h = 1e-6;
  const std::vector<double> d0 = outline(0.0), dp = outline(h), dm = outline(-h);
  double tightest = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < d0.size(); ++j) {
    const double slack = (dp[j] - dm[j]) / (2.0 * h) + vo.rate * d0[j];
    EXPECT_GT(slack, -1e-6) << j;
    tightest = std::min(tightest, slack);
  }
  EXPECT_NEAR(tightest, 0.0, 1e-5);
}

TEST(Hybrid, IsTheDecoupledCommandWhileNoFeatureIsInTheZone) {
  VisibilityGuard guard(Options(Visibility::kHybrid), PinholeCamera::Default640x480(), SquareCs(),
                        {}, 1.0);
  const Pose X = Pose::FromTranslationThetaU({0.01, 0.0, 0.03}, {0.02, 0.01, 2.0});
  const UnitCommand u = DecoupledPbvs(X);
  const VisibilityGuard::Outcome out = guard.Constrain(X, u, 0.7, 1.0);
  EXPECT_FALSE(out.active);
  EXPECT_EQ(out.command.v_hat, u.v_hat);
  EXPECT_EQ(out.command.w_hat, u.w_hat);
}

TEST(Hybrid, PullsTheBorderFeaturesInward) {
  VisibilityGuard guard(Options(Visibility::kHybrid), PinholeCamera::Default640x480(), SquareCs(),
                        {}, 1.0);
  const Pose X = NearLeftBorder();
  const UnitCommand u = Outward();
  const VisibilityGuard::Outcome out = guard.Constrain(X, u, 0.6, 1.0);
  ASSERT_TRUE(out.active);
  const std::vector<Eigen::Vector2d> s = Project(X);
  const std::vector<Eigen::Vector2d> nominal = ImageVelocity(X, Twist(u, 0.6, 1.0));
  const std::vector<Eigen::Vector2d> v = ImageVelocity(X, Twist(out.command, 0.6, 1.0));
  int in_zone = 0;
  for (std::size_t j = 0; j < s.size(); ++j) {
    if (s[j].x() - guard.window().x_min < 60.0 / 800.0) {
      ++in_zone;
      EXPECT_GT(v[j].x(), nominal[j].x()) << j;
    }
  }
  EXPECT_EQ(in_zone, 2);
}

TEST(Switched, CentresTheFeaturesWithTheTiltWhileTranslationKeepsItsCommand) {
  VisibilityGuard guard(Options(Visibility::kSwitched), PinholeCamera::Default640x480(), SquareCs(),
                        {}, 1.0);
  const Pose safe = Pose::FromTranslationThetaU({0.01, 0.0, 0.0}, {0.0, 0.0, 0.5});
  const UnitCommand us = DecoupledPbvs(safe);
  const VisibilityGuard::Outcome kept = guard.Constrain(safe, us, 1.0, 1.0);
  EXPECT_FALSE(kept.active);
  EXPECT_EQ(kept.command.w_hat, us.w_hat);

  const Pose X = PaperInitialPose({10, 60, 180}, 0.5);  // its decoupled path leaves the image
  const UnitCommand u = DecoupledPbvs(X);
  const double gv = 0.75, gw = 1.0;
  const VisibilityGuard::Outcome out = guard.Constrain(X, u, gv, gw);
  ASSERT_TRUE(out.active);
  EXPECT_EQ(out.command.v_hat, u.v_hat);
  EXPECT_EQ(out.command.w_hat.z(), u.w_hat.z());
  // The centroid moves as −λ (s̄ − s̄*), s̄* = 0 for the centred square.
  const std::vector<Eigen::Vector2d> s = Project(X);
  const std::vector<Eigen::Vector2d> v = ImageVelocity(X, Twist(out.command, gv, gw));
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero(), rate = Eigen::Vector2d::Zero();
  for (std::size_t j = 0; j < s.size(); ++j) {
    centroid += s[j] / 4.0;
    rate += v[j] / 4.0;
  }
  EXPECT_LT((rate + centroid).norm(), 1e-6);
}

ExperimentOptions LoopOptions(Visibility s) {
  ExperimentOptions o;
  o.camera = PinholeCamera::Default640x480();
  o.visibility.strategy = s;
  o.max_time_s = 20.0;
  o.stop_on_converge = true;
  return o;
}

// The 9 paper cases that start in the default camera's image, (60, 60, ·) left out.
std::vector<PaperCase> InViewCases() {
  std::vector<PaperCase> out;
  for (const PaperCase& c : PaperTableCases()) {
    if (!(c.phi_xf_deg == 60 && c.phi_yf_deg == 60)) out.push_back(c);
  }
  return out;
}

TEST(VisibilityLoop, PaperCasesLeaveWithoutTheConstraintAndStayInsideTheMarginWithIt) {
  int left = 0;
  for (const PaperCase& c : InViewCases()) {
    const Pose X0 = PaperInitialPose(c, 0.5);
    const ExperimentResult none = RunExperiment(LoopOptions(Visibility::kNone), X0);
    const double t_ideal = none.runs[0].result.convergence_time_s;
    ASSERT_GT(t_ideal, 0.0);
    if (none.runs[0].result.min_border_px < 0.0) ++left;
    for (Visibility s : {Visibility::kSwitched, Visibility::kHybrid, Visibility::kBarrier}) {
      const ExperimentOptions o = LoopOptions(s);
      const ExperimentResult r = RunExperiment(o, X0);
      for (const ModeRun& m : r.runs) {
        const std::string what = std::string(NameOf(s)) + " " + NameOf(m.mode) + " " +
                                 std::to_string(c.phi_xf_deg) + "," + std::to_string(c.phi_yf_deg) +
                                 "," + std::to_string(c.phi_z_deg);
        EXPECT_EQ(m.result.status, RunStatus::kConverged) << what;
        // The margin, less a pixel for the held command's motion inside one period.
        EXPECT_GT(m.result.min_border_px, o.visibility.margin_px - 1.0) << what;
        EXPECT_LE(m.result.convergence_time_s, 1.5 * t_ideal) << what;
        EXPECT_EQ(m.result.visibility_infeasible, 0) << what;
      }
    }
  }
  // (60, 10, 100), (60, 10, 180), (10, 60, 100), (10, 60, 180).
  EXPECT_EQ(left, 4);
}

// The constraint is applied at every refresh: each tick with the predicted pose.
TEST(VisibilityLoop, EveryStrategyKeepsTheMarginWhenThePoseIsPredictedEveryTick) {
  const Pose X0 = PaperInitialPose({10, 60, 180}, 0.5);
  for (Visibility s : {Visibility::kSwitched, Visibility::kHybrid, Visibility::kBarrier}) {
    ExperimentOptions o = LoopOptions(s);
    o.refresh = PoseRefresh::kPredict;
    for (const ModeRun& m : RunExperiment(o, X0).runs) {
      EXPECT_EQ(m.result.status, RunStatus::kConverged) << NameOf(s) << " " << NameOf(m.mode);
      EXPECT_GT(m.result.min_border_px, o.visibility.margin_px - 1.0)
          << NameOf(s) << " " << NameOf(m.mode);
    }
  }
}

TEST(VisibilityLoop, NoStrategyLeavesTheRunBitForBitAsWithoutACamera) {
  const Pose X0 = PaperInitialPose({10, 60, 180}, 0.5);
  ExperimentOptions plain;
  plain.max_time_s = 20.0;
  plain.stop_on_converge = true;
  const ExperimentResult a = RunExperiment(plain, X0);
  const ExperimentResult b = RunExperiment(LoopOptions(Visibility::kNone), X0);
  for (std::size_t i = 0; i < a.runs.size(); ++i) {
    EXPECT_EQ(a.runs[i].result.X_CsC_final.translation(),
              b.runs[i].result.X_CsC_final.translation());
    EXPECT_EQ(a.runs[i].result.X_CsC_final.rotation(), b.runs[i].result.X_CsC_final.rotation());
    EXPECT_EQ(a.runs[i].ripple_table.epsilon, b.runs[i].ripple_table.epsilon);
    EXPECT_EQ(b.runs[i].result.visibility_active_ticks, 0);
  }
  EXPECT_TRUE(std::isnan(a.runs[0].result.min_border_px));
  EXPECT_LT(b.runs[0].result.min_border_px, 0.0);
}

TEST(VisibilityLoop, TheGainTuningsEqualTimesHoldUnconstrainedAndPartWhenConstrained) {
  const Pose X0 = PaperInitialPose({10, 60, 180}, 0.5);
  const RunResult none = RunExperiment(LoopOptions(Visibility::kNone), X0).runs[0].result;
  // Eq. 13-17 make both errors reach the threshold within a few ticks of each other.
  // (The duty cycles are quantised to 1/20: within 2 %.)
  EXPECT_NEAR(none.convergence_time_translation_s, none.convergence_time_rotation_s,
              0.02 * none.convergence_time_s);
  const RunResult sw = RunExperiment(LoopOptions(Visibility::kSwitched), X0).runs[0].result;
  EXPECT_GT(sw.visibility_active_ticks, 0);
  EXPECT_GE(sw.convergence_time_translation_s, 0.0);
  EXPECT_GE(sw.convergence_time_rotation_s, 0.0);
  EXPECT_GE(sw.rotation_excursion_rad, ErrorNormsOf(X0).rotation_rad);
  // The decoupled translation is a straight line (to the held command's curvature inside a
  // period): its path is ‖t0‖ − ‖t_end‖.
  const double straight = ErrorNormsOf(X0).translation_m - none.X_CsC_final.translation().norm();
  EXPECT_NEAR(none.path_length_m, straight, 1e-3 * straight);
}

TEST(VisibilityLoop, AStrategyWithoutACameraIsRefused) {
  ExperimentOptions o;
  o.visibility.strategy = Visibility::kBarrier;
  try {
    RunExperiment(o, PaperInitialPose({10, 10, 30}, 0.5));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("needs the camera"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace pulsevs::control
