#include "core/pose.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/error.h"

namespace pulsevs {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

double MaxAbs(const Matrix3d& a, const Matrix3d& b) { return (a - b).cwiseAbs().maxCoeff(); }

// Rotation vectors over the whole range, including the delicate ends.
std::vector<Vector3d> EdgeRotationVectors() {
  std::vector<Vector3d> out;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  const double angles[] = {0.0, 1e-12,       1e-8,        1e-5,        1e-3,         0.05, 0.5,
                           2.0, M_PI - 1e-3, M_PI - 1e-6, M_PI - 1e-8, M_PI - 1e-10, M_PI};
  for (double th : angles) {
    for (int k = 0; k < 8; ++k) {
      Vector3d u(U(rng), U(rng), U(rng));
      u.normalize();
      out.push_back(th * u);
    }
  }
  out.push_back(Vector3d(M_PI, 0, 0));
  out.push_back(Vector3d(0, 0, M_PI));
  return out;
}

// The bounds on typed poses: the edges are accepted, just past them and non-finite refused.
TEST(Pose, TranslationThetaUProblemBoundsTypedPoses) {
  const Eigen::Vector3d z = Eigen::Vector3d::Zero();
  EXPECT_EQ(Pose::TranslationThetaUProblem({1e3, 0, 0}, {2 * M_PI, 0, 0}), "");
  EXPECT_EQ(Pose::TranslationThetaUProblem(z, {0, 0, -2 * M_PI}), "");
  EXPECT_NE(Pose::TranslationThetaUProblem({0, 1000.001, 0}, z).find("|t| <= 1000 m"),
            std::string::npos);
  EXPECT_NE(Pose::TranslationThetaUProblem(z, {0, 2 * M_PI + 1e-9, 0}).find("|θu| <= 2π"),
            std::string::npos);
  EXPECT_NE(Pose::TranslationThetaUProblem(z, {std::nan(""), 0, 0}), "");
  EXPECT_NE(Pose::TranslationThetaUProblem({0, 0, HUGE_VAL}, z), "");
  // Every accepted vector makes a finite, orthonormal pose.
  const Pose X = Pose::FromTranslationThetaU({1e3, 0, 0}, {0, 2 * M_PI, 0});
  EXPECT_TRUE(X.rotation().allFinite());
  EXPECT_LT((X.rotation().transpose() * X.rotation() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

TEST(ThetaU, RoundTripRotationMatricesOverWholeRange) {
  for (const Vector3d& tu : EdgeRotationVectors()) {
    const Matrix3d R = RotationFromThetaU(tu);
    EXPECT_LT(MaxAbs(R.transpose() * R, Matrix3d::Identity()), 2.5e-15) << tu.transpose();
    const Vector3d back = ThetaUFromRotation(R);
    // The rotation is recovered to round-off everywhere, except within kThetaUPiTolerance
    // of π where the axis convention may pick −u: a rotation 2(π − θ) away.
    const double near_pi = tu.norm() > M_PI - kThetaUPiTolerance ? 2.0 * (M_PI - tu.norm()) : 0;
    EXPECT_LT(MaxAbs(RotationFromThetaU(back), R), 4e-15 + near_pi) << tu.transpose();
    // ... and θu itself wherever it is unique (θ < π).
    if (tu.norm() < M_PI - 1e-8) {
      EXPECT_LT((back - tu).norm(), 1e-9 * std::max(1.0, 1.0 / (M_PI - tu.norm())) + 1e-14)
          << tu.transpose();
    }
    EXPECT_LE(back.norm(), M_PI + 1e-15);
  }
}

TEST(ThetaU, SmallAnglesAreAccurateToRelativePrecision) {
  const Vector3d tu(3e-9, -1e-9, 2e-9);
  const Vector3d back = ThetaUFromRotation(RotationFromThetaU(tu));
  EXPECT_LT((back - tu).norm(), 1e-22);
}

TEST(ThetaU, AtExactlyPiTheAxisIsDeterministic) {
  // A half-turn about u and about −u are the same matrix; the convention picks the axis
  // whose largest-magnitude component is positive, whatever the round-off in R − Rᵀ.
  const Vector3d u = Vector3d(-0.3, 0.8, -0.2).normalized();
  const Matrix3d R = 2.0 * u * u.transpose() - Matrix3d::Identity();  // exact half-turn
  // Same for the matrix written from −u (identical up to round-off).
  EXPECT_LT(
      (ThetaUFromRotation(2.0 * (-u) * (-u).transpose() - Matrix3d::Identity()) - M_PI * u).norm(),
      1e-14);
  const Vector3d expected = M_PI * u;  // its largest component (0.8) is positive
  EXPECT_LT((ThetaUFromRotation(R) - expected).norm(), 1e-14);
  // Perturb the antisymmetric part at round-off level, both signs: same answer.
  for (double eps : {1e-17, -1e-17, 1e-13, -1e-13}) {
    Matrix3d Rp = R;
    Rp(0, 1) += eps;
    Rp(1, 0) -= eps;
    EXPECT_LT((ThetaUFromRotation(Rp) - expected).norm(), 1e-12) << eps;
  }
  // The paper's φ_Z = 180° cases: rotation about an in-plane axis, then a half-turn about z.
  const Matrix3d Rpaper =
      RotationFromThetaU(Vector3d(0.2, 1.1, 0.0)) * RotationFromThetaU(Vector3d(0.0, 0.0, M_PI));
  const Vector3d tu = ThetaUFromRotation(Rpaper);
  EXPECT_NEAR(tu.norm(), M_PI, 1e-7);
  Eigen::Index imax = 0;
  tu.cwiseAbs().maxCoeff(&imax);
  EXPECT_GT(tu[imax], 0.0);
  EXPECT_LT(MaxAbs(RotationFromThetaU(tu), Rpaper), 1e-14);
}

TEST(ThetaU, JustBelowPiKeepsThePhysicalAxis) {
  const Vector3d u = Vector3d(0.1, -0.9, 0.3).normalized();  // largest component negative
  const Vector3d tu = (M_PI - 1e-6) * u;
  EXPECT_LT((ThetaUFromRotation(RotationFromThetaU(tu)) - tu).norm(), 1e-9);
}

TEST(Pose, ExpLogRoundTrip) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  for (const Vector3d& tu : EdgeRotationVectors()) {
    if (tu.norm() > M_PI - 1e-6) continue;  // log is unique below π
    const Vector3d v(U(rng), U(rng), U(rng));
    const Pose X = Pose::Exp(v, tu, 1.0);
    const Vector6d xi = X.Log();
    EXPECT_LT((xi.head<3>() - v).norm(), 1e-9) << tu.transpose();
    EXPECT_LT((xi.tail<3>() - tu).norm(), 1e-9) << tu.transpose();
  }
}

TEST(Pose, ExpIsAOneParameterGroup) {
  const Vector3d v(0.3, -0.1, 0.25), w(0.4, 1.2, -0.7);
  const Pose a = Pose::Exp(v, w, 0.3) * Pose::Exp(v, w, 0.45);
  const Pose b = Pose::Exp(v, w, 0.75);
  EXPECT_LT(MaxAbs(a.rotation(), b.rotation()), 1e-15);
  EXPECT_LT((a.translation() - b.translation()).norm(), 1e-15);
}

TEST(Pose, ExpMatchesNumericalIntegrationOfTheBodyTwist) {
  // dX/dt = X [ξ]: integrate with many tiny steps of a 4th-order method on R and p.
  const Vector3d v(0.2, -0.3, 0.1), w(-0.5, 0.8, 1.5);
  const Pose exact = Pose::Exp(v, w, 1.0);
  Matrix3d R = Matrix3d::Identity();
  Vector3d p = Vector3d::Zero();
  const int n = 20000;
  const double h = 1.0 / n;
  for (int i = 0; i < n; ++i) {
    // RK4 on (R, p): Ṙ = R[w]x, ṗ = R v.
    auto f = [&](const Matrix3d& Ri) {
      return std::pair{Matrix3d(Ri * Skew(w)), Vector3d(Ri * v)};
    };
    auto [k1R, k1p] = f(R);
    auto [k2R, k2p] = f(R + 0.5 * h * k1R);
    auto [k3R, k3p] = f(R + 0.5 * h * k2R);
    auto [k4R, k4p] = f(R + h * k3R);
    R += h / 6 * (k1R + 2 * k2R + 2 * k3R + k4R);
    p += h / 6 * (k1p + 2 * k2p + 2 * k3p + k4p);
  }
  EXPECT_LT(MaxAbs(R, exact.rotation()), 1e-11);
  EXPECT_LT((p - exact.translation()).norm(), 1e-11);
}

TEST(Pose, CompositionAndInverse) {
  const Pose X_AB = Pose::FromTranslationThetaU(Vector3d(1, 2, 3), Vector3d(0.1, 0.2, 0.3));
  const Pose X_BC = Pose::FromTranslationThetaU(Vector3d(-1, 0.5, 0), Vector3d(-0.4, 0, 1));
  const Vector3d p_C(0.3, -0.2, 0.9);
  EXPECT_LT(((X_AB * X_BC) * p_C - X_AB * (X_BC * p_C)).norm(), 1e-14);
  const Pose I = X_AB * X_AB.inverse();
  EXPECT_LT(MaxAbs(I.rotation(), Matrix3d::Identity()), 1e-15);
  EXPECT_LT(I.translation().norm(), 1e-15);
}

TEST(Pose, RejectsNonRotations) {
  Matrix3d M = Matrix3d::Identity();
  M(0, 0) = -1.0;  // reflection
  EXPECT_THROW(Pose(M, Vector3d::Zero()), InputError);
  EXPECT_THROW(Pose(2.0 * Matrix3d::Identity(), Vector3d::Zero()), InputError);
  EXPECT_THROW(Pose(Matrix3d::Identity(), Vector3d(NAN, 0, 0)), InputError);
}

}  // namespace
}  // namespace pulsevs
