// The implicit friction step (robot/friction.h) on random coupled problems: the active-set
// solution satisfies the optimality (KKT) conditions to round-off, equals coordinate
// descent's, and does not depend on the warm start.
#include "robot/friction.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <random>

namespace pulsevs::robot {
namespace {

struct Case {
  Eigen::MatrixXd M;
  Eigen::VectorXd qd, b;
  std::vector<FrictionParams> params;
  double h = 0.0005;
};

// A random mass matrix (SPD, condition up to ~1e3 like an arm with armature), velocities
// and friction levels such that some joints stick and others slip.
Case RandomCase(std::mt19937_64* rng, int n) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), pos(0.05, 1.0);
  Case c;
  Eigen::MatrixXd B(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) B(i, j) = u(*rng);
  }
  c.M = B * B.transpose() + 0.01 * Eigen::MatrixXd::Identity(n, n);
  c.qd.resize(n);
  c.b.resize(n);
  for (int i = 0; i < n; ++i) {
    c.qd[i] = (i % 3 == 0) ? 0.0 : 0.05 * u(*rng);
    c.b[i] = 0.02 * u(*rng);
    FrictionParams p;
    p.coulomb = 10.0 * pos(*rng);
    p.breakaway = p.coulomb * (1.0 + 0.5 * pos(*rng));
    p.viscous = 5.0 * pos(*rng);
    p.stribeck_velocity = 0.01;
    c.params.push_back(p);
  }
  return c;
}

struct Solved {
  Eigen::VectorXd v, tau_f;
  Eigen::Array<bool, Eigen::Dynamic, 1> stuck;
  FrictionSolution sol;
};

Solved Solve(const Case& c, const FrictionSolveOptions& o, Eigen::VectorXd start = {}) {
  Solved s;
  s.v = std::move(start);
  s.sol = SolveFrictionStep(c.M, c.h, c.qd, c.b, c.params.data(), 1.0, o, &s.v, &s.tau_f, &s.stuck);
  return s;
}

// The KKT residual of v: on a slipping joint the friction torque is exactly
// −(μ sgn v + F_v v); on a stuck one it is within ±μ. Relative to the torque scale.
double KktResidual(const Case& c, const Solved& s) {
  double worst = 0.0;
  for (int i = 0; i < c.b.size(); ++i) {
    const double mu = c.params[i].StribeckMagnitude(c.qd[i]);
    const double scale = 1.0 + std::abs(s.tau_f[i]);
    if (s.v[i] != 0.0) {
      const double expected = -(std::copysign(mu, s.v[i]) + c.params[i].viscous * s.v[i]);
      worst = std::max(worst, std::abs(s.tau_f[i] - expected) / scale);
    } else {
      worst = std::max(worst, std::max(0.0, std::abs(s.tau_f[i]) - mu) / scale);
    }
  }
  return worst;
}

TEST(FrictionStep, ActiveSetSatisfiesTheOptimalityConditions) {
  std::mt19937_64 rng(7);
  int stuck = 0, slipping = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int n = 1 + trial % 8;
    const Case c = RandomCase(&rng, n);
    const Solved s = Solve(c, FrictionSolveOptions{});
    ASSERT_TRUE(s.sol.exact) << trial;
    EXPECT_EQ(s.sol.sweeps, 0);
    EXPECT_LT(KktResidual(c, s), 1e-12) << trial;
    // τ_f is what the velocity change needs: M (v − b) = h τ_f.
    EXPECT_LT((c.M * (s.v - c.b) - c.h * s.tau_f).cwiseAbs().maxCoeff(), 1e-12) << trial;
    stuck += s.stuck.count();
    slipping += n - static_cast<int>(s.stuck.count());
  }
  EXPECT_GT(stuck, 100);  // both kinds of joints are exercised
  EXPECT_GT(slipping, 100);
}

TEST(FrictionStep, ActiveSetEqualsCoordinateDescent) {
  std::mt19937_64 rng(11);
  FrictionSolveOptions cd;
  cd.active_set = false;
  cd.max_sweeps = 100000;
  for (int trial = 0; trial < 200; ++trial) {
    const Case c = RandomCase(&rng, 6);
    const Solved a = Solve(c, FrictionSolveOptions{}), d = Solve(c, cd);
    ASSERT_TRUE(d.sol.converged) << trial;
    EXPECT_FALSE(d.sol.exact);
    EXPECT_LT((a.v - d.v).cwiseAbs().maxCoeff(), 1e-10) << trial;
    EXPECT_TRUE((a.stuck == d.stuck).all()) << trial;
  }
}

TEST(FrictionStep, WarmStartChangesTheWorkNotTheSolution) {
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int fewer = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Case c = RandomCase(&rng, 6);
    const Solved cold = Solve(c, FrictionSolveOptions{});
    Eigen::VectorXd wrong(6);
    for (int i = 0; i < 6; ++i) wrong[i] = i % 2 ? 0.0 : u(rng);  // an arbitrary pattern
    const Solved other = Solve(c, FrictionSolveOptions{}, wrong);
    const Solved warm = Solve(c, FrictionSolveOptions{}, cold.v);  // the answer's own pattern
    ASSERT_TRUE(other.sol.exact && warm.sol.exact);
    EXPECT_LT((other.v - cold.v).cwiseAbs().maxCoeff(), 1e-12) << trial;
    EXPECT_EQ(warm.sol.pivots, 0);
    EXPECT_EQ(warm.v, cold.v);
    fewer += other.sol.pivots > 0;
  }
  EXPECT_GT(fewer, 50);  // a wrong pattern does take pivots
}

// A stuck joint whose load equals its breakaway level to the last bits (the knife edge a
// stick-slip cycle passes through): the warm start from the solution is kept as it is,
// instead of freeing the joint to ±1e-18 and sticking it again until the pivots run out.
TEST(FrictionStep, LoadAtTheThresholdToRoundOffStaysStuck) {
  std::mt19937_64 rng(19);
  int cases = 0;
  for (int trial = 0; trial < 300; ++trial) {
    Case c = RandomCase(&rng, 6);
    const Solved s = Solve(c, FrictionSolveOptions{});
    for (int i = 0; i < 6; ++i) {
      if (!s.stuck[i] || c.qd[i] != 0.0) continue;  // μ_i = breakaway for a joint at rest
      const double load = std::abs(s.tau_f[i]);
      for (int ulps = 1; ulps <= 4; ++ulps) {
        Case edge = c;
        double mu = load;
        for (int k = 0; k < ulps; ++k) mu = std::nextafter(mu, 0.0);
        edge.params[i].breakaway = mu;
        edge.params[i].coulomb = std::min(edge.params[i].coulomb, mu);
        const Solved e = Solve(edge, FrictionSolveOptions{}, s.v);
        ASSERT_TRUE(e.sol.exact) << trial << " joint " << i << " ulps " << ulps;
        EXPECT_LE(e.sol.pivots, 1) << trial;
        EXPECT_LT(KktResidual(edge, e), 1e-12) << trial;
        ++cases;
      }
      break;
    }
  }
  EXPECT_GT(cases, 100);
}

TEST(FrictionStep, NoPivotsLeftFallsBackToCoordinateDescent) {
  std::mt19937_64 rng(17);
  FrictionSolveOptions o;
  o.max_pivots = 0;
  o.max_sweeps = 100000;
  int fallbacks = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const Case c = RandomCase(&rng, 6);
    const Solved s = Solve(c, o);
    if (!s.sol.exact) {
      ++fallbacks;
      EXPECT_TRUE(s.sol.converged);
      EXPECT_GT(s.sol.sweeps, 0);
      EXPECT_LT(KktResidual(c, s), 1e-9) << trial;
    }
  }
  EXPECT_GT(fallbacks, 10);
}

TEST(FrictionStep, OneJointClosedForm) {
  // m v⁺ = m b + h τ_f: sticks while the frictionless momentum m|b|/h stays within F_s.
  Case c;
  c.M = Eigen::MatrixXd::Constant(1, 1, 2.0);
  c.qd = Eigen::VectorXd::Zero(1);
  c.params.resize(1);
  c.params[0].coulomb = 1.0;
  c.params[0].breakaway = 1.5;
  c.params[0].viscous = 0.4;
  for (double b : {-0.001, 0.0002, 0.000375, 0.0004, 0.01}) {
    c.b = Eigen::VectorXd::Constant(1, b);
    const Solved s = Solve(c, FrictionSolveOptions{});
    const double excess = std::abs(c.M(0, 0) * b / c.h) - 1.5;
    const double expected = excess > 0.0 ? std::copysign(excess, b) / (c.M(0, 0) / c.h + 0.4) : 0.0;
    EXPECT_NEAR(s.v[0], expected, 1e-15) << b;
    EXPECT_EQ(s.stuck[0], expected == 0.0) << b;
  }
}

TEST(FrictionStep, OptionsValidate) {
  FrictionSolveOptions o;
  EXPECT_EQ(o.Validate(), "");
  o.max_pivots = -1;
  EXPECT_NE(o.Validate().find("max_pivots"), std::string::npos);
  o = {};
  o.max_sweeps = 0;
  EXPECT_NE(o.Validate().find("max_sweeps"), std::string::npos);
  o = {};
  o.tolerance = 0.0;
  EXPECT_NE(o.Validate().find("tolerance"), std::string::npos);
}

}  // namespace
}  // namespace pulsevs::robot
