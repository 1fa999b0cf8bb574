#include "vision/pose_filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/error.h"

namespace pulsevs::vision {
namespace {

using Eigen::Vector3d;

Pose Exp6(const Vector6d& xi) { return Pose::Exp(xi.head<3>(), xi.tail<3>(), 1.0); }

double PoseGap(const Pose& a, const Pose& b) { return (a.inverse() * b).Log().norm(); }

// A noise draw ν ~ N(0, R) (R = L Lᵀ).
Vector6d Draw(const Matrix6d& R, std::mt19937_64* rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vector6d z;
  for (int i = 0; i < 6; ++i) z[i] = n(*rng);
  return Eigen::LLT<Matrix6d>(R).matrixL() * z;
}

// A correlated, anisotropic covariance of the size of a frame's (mm, mrad).
Matrix6d FrameCovariance() {
  Matrix6d L = Matrix6d::Zero();
  L.diagonal() << 2e-4, 3e-4, 1e-3, 2e-3, 1.5e-3, 5e-4;
  L(2, 0) = 1e-4;
  L(4, 0) = 5e-4;
  L(3, 1) = -6e-4;
  return L * L.transpose();
}

const Vector3d kV(0.05, -0.02, 0.1), kW(0.3, -0.2, 0.5);

TEST(PoseFilter, AdjointMovesATwistAcrossAPose) {
  const Pose X = Pose::FromTranslationThetaU({0.3, -0.2, 0.5}, {0.4, 1.1, -0.7});
  Vector6d xi;
  xi << 0.1, -0.3, 0.2, 0.5, 0.1, -0.4;
  EXPECT_LT(PoseGap(X * Exp6(xi), Exp6(Adjoint(X) * xi) * X), 1e-14);
}

TEST(PoseFilter, StaticCameraAveragesToTheInformationSum) {
  PoseFilter f;
  const Matrix6d R = FrameCovariance();
  const Pose X = Pose::FromTranslationThetaU({0.1, 0.0, -0.2}, {0.0, 3.0, 0.1});
  std::mt19937_64 rng(7);
  const int n = 50;
  for (int k = 0; k < n; ++k) {
    f.Predict(0.04 * (k + 1), Pose());
    f.Correct(f.t(), X * Exp6(Draw(R, &rng)), R);
  }
  // H = I, P₀ = R, no motion: P_N = R / N exactly.
  EXPECT_LT((f.P() - R / n).norm() / R.norm(), 1e-9);
  EXPECT_EQ(f.corrections(), n - 1);  // the first initialises
  EXPECT_LT(PoseGap(f.X(), X), 6.0 * std::sqrt(R.trace() / n));
}

TEST(PoseFilter, KnownMotionKeepsAnExactEstimateExact) {
  PoseFilter f;
  Pose X = Pose::FromTranslationThetaU({0.2, 0.1, -0.3}, {0.5, -2.9, 0.3});
  const Matrix6d R = FrameCovariance();
  double t = 0.0;
  for (int k = 0; k < 200; ++k) {
    const double tau = k % 3 == 0 ? 0.0007 : 0.0013;  // pieces of two lengths
    const Pose d = Pose::Exp(kV * (k % 2 ? 1.0 : -0.5), kW, tau);
    t += tau;
    X = X * d;
    f.Predict(t, d);
    if (k % 20 == 5) f.Correct(t, X, R);
  }
  // Noise-free measurements of the truth and exact motion: innovations stay zero.
  EXPECT_LT(PoseGap(f.X(), X), 1e-9);
}

// A measurement delayed (applied after more motion, captured inside a piece) gives what
// applying it at its capture would have given.
TEST(PoseFilter, DelayedMeasurementEqualsAnOnTimeOne) {
  PoseFilterOptions o;
  o.process_noise_v = 1e-3;
  o.process_noise_w = 2e-3;
  PoseFilter on_time(o), late(o);
  const Matrix6d R = FrameCovariance();
  std::mt19937_64 rng(3);
  Pose X;
  double t = 0.0;
  struct Pending {
    double t_c;
    Pose Y;
  };
  std::vector<Pending> queue;
  for (int k = 0; k < 400; ++k) {
    const Pose d = Pose::Exp(kV, kW * std::cos(0.01 * k), 0.002);
    const double t1 = t + 0.002;
    if (k % 20 == 0) {  // captured mid-piece: split it there for the on-time filter
      const Pose half = Pose::Exp(kV, kW * std::cos(0.01 * k), 0.001);
      on_time.Predict(t + 0.001, half);
      const Pose Y = X * half * Exp6(Draw(R, &rng));
      on_time.Correct(t + 0.001, Y, R);
      on_time.Predict(t1, half.inverse() * d);
      queue.push_back({t + 0.001, Y});
    } else {
      on_time.Predict(t1, d);
    }
    late.Predict(t1, d);
    X = X * d;
    t = t1;
    // Three frames of latency: each arrives 60 pieces after its capture.
    while (!queue.empty() && queue.front().t_c + 0.12 <= t + 1e-12) {
      late.Correct(queue.front().t_c, queue.front().Y, R);
      queue.erase(queue.begin());
    }
  }
  for (const Pending& p : queue) late.Correct(p.t_c, p.Y, R);
  EXPECT_LT(PoseGap(on_time.X(), late.X()), 1e-9);
  EXPECT_LT((on_time.P() - late.P()).norm() / on_time.P().norm(), 1e-8);
}

// A filter initialised with X = I at t = 0.04 s (covariance FrameCovariance()).
PoseFilter Started(const PoseFilterOptions& o) {
  PoseFilter f(o);
  f.Predict(0.04, Pose());
  f.Correct(0.04, Pose(), FrameCovariance());
  return f;
}

TEST(PoseFilter, GatesAnOutlierAndRefusesWhatIsTooOld) {
  PoseFilterOptions o;
  o.history_s = 0.1;
  PoseFilter f = Started(o);
  const Matrix6d R = FrameCovariance();
  const Pose before = f.X();
  f.Predict(0.08, Pose());
  Vector6d far = Vector6d::Zero();
  far[0] = 100.0 * std::sqrt(R(0, 0));
  const FilterStep s = f.Correct(0.08, Exp6(far), R);
  EXPECT_EQ(s.outcome, FilterOutcome::kGated);
  EXPECT_GT(s.mahalanobis2, o.gate_chi2);
  EXPECT_EQ(f.gated(), 1);
  EXPECT_LT(PoseGap(f.X(), before), 1e-15);
  for (int k = 3; k < 10; ++k) f.Predict(0.04 * k, Pose());  // the anchor folds forward
  EXPECT_EQ(f.Correct(0.1, Pose(), R).outcome, FilterOutcome::kTooOld);
  EXPECT_EQ(f.too_old(), 1);
}

// A filter whose motion model drifted refuses every frame; reinit_after_gated outliers in a
// row start it again from the last.
TEST(PoseFilter, OutliersInARowReinitialiseIt) {
  PoseFilterOptions o;
  o.reinit_after_gated = 3;
  PoseFilter f = Started(o);
  const Matrix6d R = FrameCovariance();
  Vector6d far = Vector6d::Zero();
  far[2] = 0.1;  // 100 σ in z
  const Pose Y = Exp6(far);
  for (int k = 2; k <= 3; ++k) {
    f.Predict(0.04 * k, Pose());
    EXPECT_EQ(f.Correct(f.t(), Y, R).outcome, FilterOutcome::kGated);
  }
  f.Predict(0.16, Pose());
  EXPECT_EQ(f.Correct(f.t(), Y, R).outcome, FilterOutcome::kInitialised);
  EXPECT_EQ(f.reinitialised(), 1);
  EXPECT_LT(PoseGap(f.X(), Y), 1e-15);
  EXPECT_LT((f.P() - R).norm(), 1e-18);
}

// Wilson–Hilferty: the p-quantile of χ²(k), z its normal quantile.
double Chi2Quantile(double k, double z) {
  const double a = 2.0 / (9.0 * k);
  return k * std::pow(1.0 - a + z * std::sqrt(a), 3);
}

// Consistency (Bar-Shalom): over N independent runs the mean NEES at a step lies in
// [χ²_{6N}(0.025), χ²_{6N}(0.975)] / N with probability 0.95; here at three steps.
TEST(PoseFilter, NeesOfSeededRunsStaysInsideTheChiSquareBand) {
  PoseFilterOptions o;
  o.process_noise_v = 2e-3;
  o.process_noise_w = 4e-3;
  const Matrix6d R = FrameCovariance();
  const int runs = 300;
  const int checks[3] = {1, 10, 40};
  double sum[3] = {0, 0, 0};
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n01(0.0, 1.0);
  for (int r = 0; r < runs; ++r) {
    PoseFilter f(o);
    Pose X = Pose::FromTranslationThetaU({0.1, -0.1, 0.4}, {0.2, 0.3, 3.0});
    double t = 0.0;
    int frame = 0;
    for (int k = 1; k <= 40 * 20; ++k) {
      const Pose d = Pose::Exp(kV, kW, 0.002);
      // The truth's random walk, as the model has it: w ~ N(0, Q τ) at the piece's end.
      Vector6d w;
      for (int i = 0; i < 6; ++i) {
        w[i] = n01(rng) * std::sqrt(0.002) * (i < 3 ? o.process_noise_v : o.process_noise_w);
      }
      X = X * d * Exp6(w);
      t += 0.002;
      f.Predict(t, d);
      if (k % 20 != 0) continue;
      ++frame;
      const FilterStep s = f.Correct(t, X * Exp6(Draw(R, &rng)), R);
      for (int c = 0; c < 3; ++c) {
        if (frame == checks[c]) sum[c] += Nees(s.X, s.P, X);
      }
    }
  }
  const double lo = Chi2Quantile(6.0 * runs, -1.959964) / runs;
  const double hi = Chi2Quantile(6.0 * runs, 1.959964) / runs;
  for (int c = 0; c < 3; ++c) {
    EXPECT_GT(sum[c] / runs, lo) << "frame " << checks[c];
    EXPECT_LT(sum[c] / runs, hi) << "frame " << checks[c];
  }
}

TEST(PoseFilter, CovarianceConversionsMatchTheirPerturbations) {
  // Body perturbation ε of X maps to (δt, δθ) = diag(R, R) ε in the parent frame.
  const Pose X = Pose::FromTranslationThetaU({0.3, -0.2, 0.5}, {0.4, 1.1, -0.7});
  Vector6d eps;
  eps << 1e-6, -2e-6, 3e-6, 2e-6, 1e-6, -1e-6;
  const Pose Xp = X * Exp6(eps);
  Matrix6d B = Matrix6d::Zero();
  B.topLeftCorner<3, 3>() = X.rotation();
  B.bottomRightCorner<3, 3>() = X.rotation();
  const Vector6d d_parent = B * eps;
  EXPECT_LT((Xp.translation() - X.translation() - d_parent.head<3>()).norm(), 1e-11);
  EXPECT_LT(
      (ThetaUFromRotation(Xp.rotation() * X.rotation().transpose()) - d_parent.tail<3>()).norm(),
      1e-11);
  // X_C*C = X_C*T X_CT⁻¹ with X_CT perturbed as (δp, δθ): the body error of X_C*C is −A δ.
  const Pose X_CsT = Pose::FromTranslationThetaU({0, 0, 0.5}, {0, 0, 0});
  const Pose X_CT = Pose::FromTranslationThetaU({0.02, -0.01, 0.6}, {0.1, -0.2, 3.0});
  Vector6d delta;
  delta << 2e-6, -1e-6, 3e-6, -2e-6, 1e-6, 2e-6;
  const Pose X_CT_pert(RotationFromThetaU(delta.tail<3>()) * X_CT.rotation(),
                       X_CT.translation() + delta.head<3>());
  const Vector6d e = ((X_CsT * X_CT.inverse()).inverse() * (X_CsT * X_CT_pert.inverse())).Log();
  Matrix6d A = Matrix6d::Identity();
  A.topRightCorner<3, 3>() = Skew(X_CT.translation());
  EXPECT_LT((e + A * delta).norm(), 1e-10);
  const Matrix6d S = FrameCovariance();
  EXPECT_LT((CsCCovarianceFromEstimate(X_CT, S) - A * S * A.transpose()).norm(), 1e-18);
}

TEST(PoseFilter, RefusesInvalidOptions) {
  PoseFilterOptions o;
  o.process_noise_v = -1.0;
  EXPECT_THROW(PoseFilter{o}, InputError);
  o = {};
  o.history_s = 0.0;
  EXPECT_THROW(PoseFilter{o}, InputError);
}

}  // namespace
}  // namespace pulsevs::vision
