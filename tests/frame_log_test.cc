#include "sim/frame_log.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace pulsevs::sim {
namespace {

double Field(const std::vector<std::pair<std::string, double>>& f, const std::string& key) {
  for (const auto& [k, v] : f) {
    if (k == key) return v;
  }
  ADD_FAILURE() << "no field " << key;
  return std::nan("");
}

// A static camera seen N times with the same unit-noise information J and centre errors of σ
// px per axis: each frame's bound is σ² J⁻¹, the posterior bound after k frames σ² J⁻¹ / k, so
// the RMS over the frames of the latter is σ √(tr J⁻¹ · H_N / N), H_N the harmonic number.
TEST(FrameLog, BoundsOfAStaticCameraAreTheInformationSum) {
  vision::Matrix6d L = vision::Matrix6d::Identity();
  L.diagonal() << 900, 700, 300, 2000, 1500, 800;
  L(3, 1) = 250;
  const vision::Matrix6d J = L * L.transpose();
  const vision::Matrix6d C = J.inverse();
  const double sigma = 0.02;
  const int n = 40;
  FrameLog log;
  log.Reset(false, true);
  double harmonic = 0.0;
  for (int k = 0; k < n; ++k) {
    FrameRecord f;
    f.index = k;
    f.information = J;
    f.centres = 4;
    f.centre_sq_error_px2 = 4 * 2 * sigma * sigma;  // σ per axis
    f.covariance = C;
    log.Add(f);
    vision::FilterStep s;
    s.outcome = vision::FilterOutcome::kCorrected;
    s.valid = true;
    s.P = C / (k + 1);
    log.Received(k, s);
    harmonic += 1.0 / (k + 1);
  }
  const auto fields = log.FilterFields();
  const double tt = C.topLeftCorner<3, 3>().trace(), tr = C.bottomRightCorner<3, 3>().trace();
  EXPECT_NEAR(Field(fields, "centre_error_px"), sigma, 1e-15);
  EXPECT_NEAR(Field(fields, "pose_crb_rms_m"), sigma * std::sqrt(tt), 1e-12 * sigma);
  EXPECT_NEAR(Field(fields, "pose_crb_rms_rad"), sigma * std::sqrt(tr), 1e-12 * sigma);
  EXPECT_NEAR(Field(fields, "filter_pcrb_rms_m"), sigma * std::sqrt(tt * harmonic / n),
              1e-12 * sigma);
  EXPECT_NEAR(Field(fields, "filter_pcrb_rms_rad"), sigma * std::sqrt(tr * harmonic / n),
              1e-12 * sigma);
  EXPECT_EQ(Field(fields, "filter_corrections"), n);
}

// Information moves with the camera: a frame's J about the body error at one pose, seen again
// after the camera turned by Δ, is Ad(Δ)ᵀ J Ad(Δ) there; two frames with those informations
// give the bound (J' + Ad(Δ)ᵀ J Ad(Δ))⁻¹ at the second.
TEST(FrameLog, PosteriorBoundTransportsTheInformationWithTheTrueMotion) {
  vision::Matrix6d J1 = vision::Matrix6d::Identity() * 4e5;
  J1(0, 0) = 9e6;  // well known along x of the first pose only
  vision::Matrix6d J2 = vision::Matrix6d::Identity() * 4e5;
  J2(1, 1) = 9e6;
  const Pose X1 = Pose::FromTranslationThetaU({0.01, 0.0, 0.0}, {0.0, 0.0, 0.0});
  const Pose X2 = Pose::FromTranslationThetaU({0.05, -0.02, 0.01}, {0.3, -0.2, 1.0});
  FrameLog log;
  log.Reset(false, true);
  for (int k = 0; k < 2; ++k) {
    FrameRecord f;
    f.index = k;
    f.X_CsC_true = k == 0 ? X1 : X2;
    f.information = k == 0 ? J1 : J2;
    f.centres = 1;
    f.centre_sq_error_px2 = 2.0;  // σ_c = 1
    log.Add(f);
  }
  const vision::Matrix6d A = vision::Adjoint(X1.inverse() * X2);
  const vision::Matrix6d C = (J2 + A.transpose() * J1 * A).inverse();
  // The first frame is still waiting: the second's bound is what the log holds for it.
  const double tt = C.topLeftCorner<3, 3>().trace(), tr = C.bottomRightCorner<3, 3>().trace();
  EXPECT_NEAR(log.Waiting(1)->pcrb_t, tt, 1e-10 * tt);
  EXPECT_NEAR(log.Waiting(1)->pcrb_r, tr, 1e-10 * tr);
  // The filter's own propagation (P ← Ad(Δ⁻¹) P Ad(Δ⁻¹)ᵀ) fed the same informations as
  // measurement covariances gives the same covariance.
  vision::PoseFilter filter;
  filter.Predict(0.04, Pose());
  filter.Correct(0.04, X1, J1.inverse());
  filter.Predict(0.08, X1.inverse() * X2);
  const vision::FilterStep step = filter.Correct(0.08, filter.X(), J2.inverse());
  const double ft = step.P.topLeftCorner<3, 3>().trace();
  const double fr = step.P.bottomRightCorner<3, 3>().trace();
  EXPECT_NEAR(ft, tt, 1e-9 * tt);
  EXPECT_NEAR(fr, tr, 1e-9 * tr);
  // Without the transport (J1 + J2) the bound would differ.
  const vision::Matrix6d C0 = (J2 + J1).inverse();
  EXPECT_GT(std::abs(C0.topLeftCorner<3, 3>().trace() - tt), 1e-3 * tt);
}

}  // namespace
}  // namespace pulsevs::sim
