// Pose estimator: refined estimate at the Cramér–Rao bound, honest covariance, planar
// ambiguity handling, degenerate input.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "core/lens.h"
#include "core/target.h"
#include "io/camera_io.h"
#include "io/target_io.h"
#include "vision/detector.h"
#include "vision/pose_estimator.h"
#include "vision/pose_study.h"

namespace pulsevs::vision {
namespace {

constexpr double kDeg = M_PI / 180.0;

std::vector<Correspondence> Project(const PlanarTarget& t, const PinholeCamera& cam,
                                    const Pose& X_CT) {
  std::vector<Correspondence> c;
  for (std::size_t i = 0; i < t.features.size(); ++i) {
    Correspondence k;
    k.p_T = t.features[i].p_TF_T;
    k.uv = cam.ToPixel(ProjectNormalized(X_CT * k.p_T));
    k.sigma_px = 1.0;
    k.feature_index = static_cast<int>(i);
    c.push_back(k);
  }
  return c;
}

class CrbTest : public ::testing::TestWithParam<const char*> {};

// The refined estimate's RMS error is within 1.05x the CRB (1000 trials, fixed seed), and
// the predicted covariance matches the empirical one within 10 % per axis.
TEST_P(CrbTest, RefinedReachesBoundAndCovarianceIsHonest) {
  PoseStudyOptions o;
  o.poses = {NamedStudyPose(GetParam())};
  o.sigmas_px = {0.1, 0.5, 1.0};
  o.trials = 1000;
  o.seed = 20240611;
  const auto rows = RunPoseStudy(o);
  ASSERT_EQ(rows.size(), 3u);
  for (const auto& r : rows) {
    SCOPED_TRACE("sigma " + std::to_string(r.sigma_px));
    EXPECT_EQ(r.flips, 0);
    EXPECT_EQ(r.failures, 0);
    EXPECT_LE(r.ratio_rot, 1.05);
    EXPECT_LE(r.ratio_trans, 1.05);
    // Sanity: the RMS error cannot be far below the bound either (an unbiased estimator).
    EXPECT_GE(r.ratio_rot, 0.9);
    EXPECT_GE(r.ratio_trans, 0.9);
    for (int k = 0; k < 6; ++k) {
      const double emp = std::sqrt(r.empirical_cov(k, k));
      const double pred = std::sqrt(r.mean_pred_cov(k, k));
      EXPECT_NEAR(pred / emp, 1.0, 0.10) << "axis " << k;
    }
    EXPECT_NEAR(r.pred_rot_deg / r.rms_rot_deg, 1.0, 0.10);
    EXPECT_NEAR(r.pred_trans_mm / r.rms_trans_mm, 1.0, 0.10);
  }
}

INSTANTIATE_TEST_SUITE_P(Poses, CrbTest, ::testing::Values("tilted", "fronto"));

// Sigmas whose square underflows (or that exceed any image) are refused by Validate; at
// the accepted extremes every cell is a finite number.
TEST(PoseStudyTest, SigmaRangeIsCheckedAndExtremesStayFinite) {
  PoseStudyOptions o;
  o.poses = {NamedStudyPose("tilted")};
  o.trials = 20;
  for (double s : {1e-300, 0.0, -1.0, 1e4, std::nan("")}) {
    o.sigmas_px = {s};
    EXPECT_NE(o.Validate().find("sigma must be in [1e-06, 1000] px"), std::string::npos) << s;
  }
  o.sigmas_px = {kMinSigmaPx, kMaxSigmaPx};
  ASSERT_EQ(o.Validate(), "");
  const auto rows = RunPoseStudy(o);
  EXPECT_EQ(rows[0].status, "ok");
  EXPECT_EQ(rows[0].failures, 0);
  for (const std::string& out : {PoseStudyCsv(rows), PoseStudyMarkdown(rows)}) {
    EXPECT_EQ(out.find("nan"), std::string::npos) << out;
    EXPECT_EQ(out.find("inf"), std::string::npos) << out;
  }
}

// A row with no pose or no bound prints empty cells (CSV) or dashes (markdown) and names its
// status, never NaN or inf.
TEST(PoseStudyTest, RowsWithoutValuesPrintStatusNotNan) {
  PoseStudyRow none;
  none.pose = "p";
  none.sigma_px = 1.0;
  none.estimator = "ours";
  none.failures = 20;
  none.rms_rot_deg = none.ratio_rot = none.ratio_trans = std::nan("");
  none.status = "no_pose";
  PoseStudyRow nocrb = none;
  nocrb.status = "no_crb";
  nocrb.failures = 0;
  nocrb.rms_rot_deg = 1.0;
  nocrb.crb_rot_deg = 0.0;
  nocrb.ratio_rot = std::numeric_limits<double>::infinity();
  const std::string csv = PoseStudyCsv({none, nocrb});
  EXPECT_NE(csv.find("p,1,ours,,,0,0,,,0,0.000,20,no_pose,0,,,,,0,,\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("p,1,ours,1,0,,,,,0,0.000,0,no_crb,0,,,,,0,,\n"), std::string::npos) << csv;
  const std::string md = PoseStudyMarkdown({none, nocrb});
  for (const std::string& out : {csv, md}) {
    EXPECT_EQ(out.find("nan"), std::string::npos) << out;
    EXPECT_EQ(out.find("inf"), std::string::npos) << out;
  }
  EXPECT_NE(md.find("| p | 1 | ours | – | – | 0.0000 | 0.0000 | – | – |"), std::string::npos) << md;
}

TEST(PoseEstimatorTest, NoiseFreeIsExact) {
  const PlanarTarget t = PlanarTarget::PaperSquare();
  const PinholeCamera cam;
  for (const char* name : {"tilted", "fronto"}) {
    const Pose X = NamedStudyPose(name).X_CT;
    PoseEstimator est;
    const PoseEstimate e = est.Estimate(Project(t, cam, X), cam);
    ASSERT_TRUE(e.status == Status::kOk || e.status == Status::kAmbiguous) << e.message;
    const Vector6d d = PoseError(e.X_CT, X);
    EXPECT_LT(d.head<3>().norm(), 1e-9) << name;
    EXPECT_LT(d.tail<3>().norm(), 1e-9) << name;
    EXPECT_LT(e.rms_reprojection_px, 1e-7);
  }
}

// A strong tilt has a second planar solution far from the first; with a prior the
// estimator picks the branch consistent with it when the data cannot decide.
TEST(PoseEstimatorTest, PriorDecidesAmbiguousCandidates) {
  const PlanarTarget t = PlanarTarget::PaperSquare();
  PinholeCamera cam;
  // Weak perspective (far, small target): both IPPE branches fit the data.
  const Pose X = Pose::FromTranslationThetaU({0, 0, 3.0}, Eigen::Vector3d(25, 0, 0) * kDeg);
  PoseEstimator est;
  const auto c = Project(t, cam, X);
  const PoseEstimate free = est.Estimate(c, cam);
  ASSERT_EQ(free.num_candidates, 2);
  ASSERT_GT(RotationDistance(free.candidates[0], free.candidates[1]), 10 * kDeg);
  const Pose wrong =
      RotationDistance(free.candidates[0], X) < 1e-6 ? free.candidates[1] : free.candidates[0];
  // Noise-free data still prefers the truth (χ² 0) unless the gap is below threshold.
  PoseEstimatorOptions o;
  o.ambiguity_chi2_gap = 1e6;  // treat as ambiguous: only the prior can decide
  PoseEstimator amb(o);
  const PoseEstimate no_prior = amb.Estimate(c, cam);
  EXPECT_EQ(no_prior.status, Status::kAmbiguous);
  const PoseEstimate with_true_prior = amb.Estimate(c, cam, &X);
  EXPECT_EQ(with_true_prior.status, Status::kOk);
  EXPECT_TRUE(with_true_prior.used_prior);
  EXPECT_LT(RotationDistance(with_true_prior.X_CT, X), 1e-6);
  const PoseEstimate with_wrong_prior = amb.Estimate(c, cam, &wrong);
  EXPECT_LT(RotationDistance(with_wrong_prior.X_CT, wrong), 1e-6);
}

// Paper-dots with disc 3 hidden: discs 0, 1, 2 and the orientation dot on the edge 0-1 (no
// homography). With the camera centre in the plane through disc 2 perpendicular to that
// edge (x = 0.05 in T; near it, as at the desired pose, the problem is ill-conditioned),
// the points fit two poses exactly, the plane turned about the edge. The estimator finds
// both, calls them ambiguous from the points alone, lets a prior decide, and with the discs'
// imaged-ellipse moments picks the true one, prior or not.
TEST(PoseEstimatorTest, CollinearTripleHasTwoSolutionsThatDiscShapesDecide) {
  const PinholeCamera cam;
  const Eigen::Matrix3d R =
      Pose::FromTranslationThetaU({0, 0, 0}, Eigen::Vector3d(12, -8, 5) * kDeg).rotation();
  const Eigen::Vector3d c_T(0.05, 0.01, -0.5);  // the camera centre in T
  const Pose X(R, -R * c_T);
  const std::vector<Eigen::Vector3d> p = {
      {-0.05, -0.05, 0}, {0.05, -0.05, 0}, {0.05, 0.05, 0}, {0, -0.05, 0}};
  const std::vector<double> radius = {0.009, 0.009, 0.009, 0.004};
  std::vector<Correspondence> c;
  for (std::size_t i = 0; i < p.size(); ++i) {
    Correspondence k;
    k.p_T = p[i];
    k.uv = cam.ToPixel(ProjectNormalized(X * p[i]));
    k.sigma_px = 0.02;
    k.feature_index = i < 3 ? static_cast<int>(i) : -1;
    c.push_back(k);
  }
  PoseEstimator est;
  const PoseEstimate points_only = est.Estimate(c, cam);
  EXPECT_EQ(points_only.status, Status::kAmbiguous) << points_only.message;
  ASSERT_EQ(points_only.num_candidates, 2);
  const double apart = RotationDistance(points_only.candidates[0], points_only.candidates[1]);
  EXPECT_GT(apart, 5 * kDeg);
  EXPECT_LT(points_only.candidate_chi2[0], 1e-6);
  EXPECT_LT(points_only.candidate_chi2[1], 1e-6);
  const int truth = RotationDistance(points_only.candidates[0], X) < 1e-6 ? 0 : 1;
  ASSERT_LT(RotationDistance(points_only.candidates[truth], X), 1e-6);
  const Pose mirror = points_only.candidates[1 - truth];
  EXPECT_LT(RotationDistance(est.Estimate(c, cam, &mirror).X_CT, mirror), 1e-6);
  EXPECT_LT(RotationDistance(est.Estimate(c, cam, &X).X_CT, X), 1e-6);

  const Eigen::Matrix3d H = PlaneToPixelHomography(X, cam);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Eigen::Matrix2d J = HomographyJacobian(H, p[i].head<2>());
    c[i].moments = radius[i] * radius[i] / 4.0 * J * J.transpose();
  }
  for (const Pose* prior : {static_cast<const Pose*>(nullptr), &mirror}) {
    const PoseEstimate shaped = est.Estimate(c, cam, prior);
    EXPECT_EQ(shaped.status, Status::kOk) << shaped.message;
    EXPECT_LT(RotationDistance(shaped.X_CT, X), 1e-6);
    EXPECT_LT((shaped.X_CT.translation() - X.translation()).norm(), 1e-7);
  }
}

// Options are checked once, the camera whenever it changes: a bad camera after a good one
// (and a good one after it) is still seen.
TEST(PoseEstimatorTest, InvalidOptionsAndCamerasAreReportedEveryCall) {
  const PlanarTarget t = PlanarTarget::PaperSquare();
  const PinholeCamera good;
  const Pose X = Pose::FromTranslationThetaU({0, 0, 0.5}, Eigen::Vector3d(10, 5, 0) * kDeg);
  const auto c = Project(t, good, X);
  PoseEstimator est;
  EXPECT_EQ(est.Estimate(c, good).status, Status::kOk);
  PinholeCamera bad = good;
  bad.fx = -1.0;
  for (int k = 0; k < 2; ++k) {
    const PoseEstimate e = est.Estimate(c, bad);
    EXPECT_EQ(e.status, Status::kFailed);
    EXPECT_NE(e.message.find("invalid camera"), std::string::npos) << e.message;
  }
  EXPECT_EQ(est.Estimate(c, good).status, Status::kOk);
  PoseEstimatorOptions o;
  o.max_iterations = -1;
  ASSERT_FALSE(o.Validate().empty());
  PoseEstimator bad_options(o);
  for (int k = 0; k < 2; ++k) {
    const PoseEstimate e = bad_options.Estimate(c, good);
    EXPECT_EQ(e.status, Status::kFailed);
    EXPECT_NE(e.message.find("invalid options"), std::string::npos) << e.message;
  }
}

TEST(PoseEstimatorTest, DegenerateInputsReturnStatus) {
  const PinholeCamera cam;
  PoseEstimator est;
  const PlanarTarget t = PlanarTarget::PaperSquare();
  const Pose X = NamedStudyPose("tilted").X_CT;
  auto c = Project(t, cam, X);
  // Fewer than 4 points.
  auto three = c;
  three.pop_back();
  EXPECT_EQ(est.Estimate(three, cam).status, Status::kTooFewFeatures);
  EXPECT_EQ(est.Estimate({}, cam).status, Status::kTooFewFeatures);
  // Collinear target points.
  auto col = c;
  for (int i = 0; i < 4; ++i) col[i].p_T = Eigen::Vector3d(0.01 * i, 0.02 * i, 0);
  EXPECT_EQ(est.Estimate(col, cam).status, Status::kFailed);
  // Coincident image points.
  auto same = c;
  for (auto& k : same) k.uv = Eigen::Vector2d(100, 100);
  EXPECT_EQ(est.Estimate(same, cam).status, Status::kFailed);
  // Non-finite and bad sigma.
  auto nan = c;
  nan[2].uv.x() = std::nan("");
  EXPECT_EQ(est.Estimate(nan, cam).status, Status::kFailed);
  auto zero_sigma = c;
  zero_sigma[0].sigma_px = 0.0;
  EXPECT_EQ(est.Estimate(zero_sigma, cam).status, Status::kFailed);
  // Points behind the camera: the mirrored image (all pixels reflected through the
  // principal point) is what a target behind the camera would project to.
  const Pose behind = Pose::FromTranslationThetaU({0, 0, -0.5}, {0, 0, 0});
  auto back = c;
  for (auto& k : back) k.uv = cam.ToPixel(ProjectNormalized(behind * k.p_T));
  const PoseEstimate eb = est.Estimate(back, cam);
  if (eb.ok()) {  // a valid in-front solution may exist; it must then be in front
    for (const auto& k : back) EXPECT_GT((eb.X_CT * k.p_T).z(), 0.0);
  }
  // Random garbage pixels never crash.
  auto garbage = c;
  garbage[0].uv = {1e6, -1e6};
  garbage[1].uv = {-3, 2e5};
  (void)est.Estimate(garbage, cam);
  // Invalid options.
  PoseEstimatorOptions bad;
  bad.max_iterations = 0;
  EXPECT_FALSE(bad.Validate().empty());
  EXPECT_EQ(PoseEstimator(bad).Estimate(c, cam).status, Status::kFailed);
}

TEST(PoseEstimatorTest, RobustLossRejectsOneOutlierAmongMany) {
  // 7x5 grid, one grossly wrong correspondence: Cauchy keeps the estimate close.
  PlanarTarget t;
  for (int r = 0; r < 5; ++r) {
    for (int k = 0; k < 7; ++k) {
      t.features.push_back(
          {Eigen::Vector3d(0.02 * (k - 3), 0.02 * (r - 2), 0), FeatureKind::kDisc, 0.0});
    }
  }
  const PinholeCamera cam;
  const Pose X = NamedStudyPose("tilted").X_CT;
  auto c = Project(t, cam, X);
  c[10].uv += Eigen::Vector2d(25, -18);
  PoseEstimatorOptions o;
  o.loss = RobustLoss::kCauchy;
  o.loss_scale = 2.0;
  PoseEstimator robust(o), plain;
  const double e_rob = PoseError(robust.Estimate(c, cam).X_CT, X).tail<3>().norm();
  const double e_pl = PoseError(plain.Estimate(c, cam).X_CT, X).tail<3>().norm();
  EXPECT_LT(e_rob, 0.2 * e_pl);
}

TEST(PoseEstimatorTest, CramerRaoMatchesKnownScaling) {
  // The bound scales with σ²: doubling σ doubles the standard deviations.
  const PlanarTarget t = PlanarTarget::PaperSquare();
  const PinholeCamera cam;
  const Pose X = NamedStudyPose("tilted").X_CT;
  Matrix6d a, b;
  ASSERT_TRUE(CramerRaoCovariance(t.Points(), cam, X, 0.5, &a));
  ASSERT_TRUE(CramerRaoCovariance(t.Points(), cam, X, 1.0, &b));
  EXPECT_NEAR((b - 4.0 * a).norm() / b.norm(), 0.0, 1e-12);
  // Collinear points: singular information.
  std::vector<Eigen::Vector3d> col = {{0, 0, 0}, {0.1, 0, 0}, {0.2, 0, 0}, {0.3, 0, 0}};
  EXPECT_FALSE(CramerRaoCovariance(col, cam, X, 1.0, &a));
}

// On a distorted camera a disc's measured centre is the centroid of its distorted image
// (core/lens.h DistortedDiscCentroid), not the distorted image of its centre. Synthetic
// exact detections of paper-dots at a known pose: the plain estimate is biased; the
// pipeline's correction (measured − ImagedDiscCentreOffset at the estimate, refined from it,
// vision/pipeline.cc) recovers the pose to round-off in two rounds, for the TUM RGB-D fr1
// (plumb_bob) and TUM VI (equidistant) cameras.
TEST(PoseEstimatorTest, DistortedDiscCentroidBiasIsCorrected) {
  const std::string assets = std::string(PULSEVS_SOURCE_DIR) + "/assets";
  const PlanarTarget t = io::LoadTarget("paper-dots", assets).target;
  const Pose X = Pose::FromTranslationThetaU({0.07, 0.05, 0.32}, {0.35, -0.45, 0.1});
  for (const char* file : {"tum-fr1-640x480.yaml", "tum-vi-512x512.yaml"}) {
    SCOPED_TRACE(file);
    const PinholeCamera cam = io::LoadCamera(assets + "/cameras/" + file);
    ASSERT_TRUE(cam.HasDistortion());
    std::vector<Correspondence> measured;
    for (std::size_t i = 0; i < t.features.size(); ++i) {
      const TargetFeature& f = t.features[i];
      ASSERT_EQ(f.kind, FeatureKind::kDisc);
      Correspondence k;
      k.p_T = f.p_TF_T;
      const std::optional<Eigen::Vector2d> g =
          DistortedDiscCentroid(X, cam, f.p_TF_T.head<2>(), f.radius_m);
      ASSERT_TRUE(g.has_value());
      ASSERT_TRUE(cam.InImage(*g, 20.0));
      k.uv = *g;
      k.feature_index = static_cast<int>(i);
      measured.push_back(k);
    }
    PoseEstimator est;
    PoseEstimate e = est.Estimate(measured, cam);
    ASSERT_TRUE(e.ok()) << e.message;
    const Vector6d err0 = PoseError(e.X_CT, X);
    // The correction as it was before lens distortion was modelled: the dual-conic offset
    // of the undistorted camera, applied to the distorted pixels.
    PinholeCamera pinhole = cam;
    pinhole.distortion_model = "none";
    const PoseEstimate first = e;
    Vector6d err = err0, err_pinhole = err0;
    const PinholeCamera* const models[] = {&pinhole, &cam};
    for (const PinholeCamera* model : models) {
      e = first;
      for (int round = 0; round < 2; ++round) {
        std::vector<Correspondence> corrected = measured;
        for (std::size_t i = 0; i < measured.size(); ++i) {
          corrected[i].uv -=
              ImagedDiscCentreOffset(e.X_CT, *model, measured[i].p_T, t.features[i].radius_m);
        }
        e = est.RefineFrom(corrected, cam, e.X_CT);
        ASSERT_TRUE(e.ok()) << e.message;
        (model == &cam ? err : err_pinhole) = PoseError(e.X_CT, X);
      }
    }
    std::printf(
        "%s: translation error %.3g m uncorrected, %.3g m with the pinhole ellipse "
        "correction, %.3g m corrected (rotation %.3g, %.3g, %.3g rad)\n",
        file, err0.head<3>().norm(), err_pinhole.head<3>().norm(), err.head<3>().norm(),
        err0.tail<3>().norm(), err_pinhole.tail<3>().norm(), err.tail<3>().norm());
    EXPECT_GT(err0.head<3>().norm(), 1e-5);         // visibly biased without the correction
    EXPECT_GT(err_pinhole.head<3>().norm(), 1e-7);  // and with the distortion ignored in it
    EXPECT_LT(err.head<3>().norm(), 1e-6);
    EXPECT_LT(err.tail<3>().norm(), 1e-6);
    EXPECT_LT(e.rms_reprojection_px, 1e-5);
  }
}

// Without distortion the disc-centre offset is the dual-conic one, unchanged (bit for bit).
TEST(PoseEstimatorTest, UndistortedDiscOffsetIsTheEllipseCentreOffset) {
  PinholeCamera cam;
  cam.distortion = {0, 0, 0, 0, 0};
  const Pose X = NamedStudyPose("tilted").X_CT;
  const Eigen::Vector3d c(0.05, -0.05, 0.0);
  const Eigen::Matrix3d H = PlaneToPixelHomography(X, cam);
  const Eigen::Vector3d q = H * Eigen::Vector3d(c.x(), c.y(), 1.0);
  const Eigen::Vector2d expect = *ImagedCircleCentre(H, c.head<2>(), 0.009) - q.head<2>() / q.z();
  EXPECT_EQ(ImagedDiscCentreOffset(X, cam, c, 0.009), expect);
}

// OpenCV's solvePnP on a fisheye camera: the points are undistorted by cv::fisheye first.
TEST(PoseEstimatorTest, OpenCvPnpOnAFisheyeCamera) {
  const std::string assets = std::string(PULSEVS_SOURCE_DIR) + "/assets";
  const PinholeCamera cam = io::LoadCamera(assets + "/cameras/tum-vi-512x512.yaml");
  const PlanarTarget t = PlanarTarget::PaperSquare();
  const Pose X = Pose::FromTranslationThetaU({0.05, -0.03, 0.3}, {0.2, 0.3, 0.0});
  std::vector<Correspondence> c;
  for (const Eigen::Vector3d& p : t.Points()) {
    Correspondence k;
    k.p_T = p;
    k.uv = DistortedPixel(cam, X * p);
    c.push_back(k);
  }
  for (const char* m : {"iterative", "sqpnp", "ippe"}) {
    const PoseEstimate e = EstimatePoseOpenCv(m, c, cam);
    ASSERT_TRUE(e.ok()) << m << ": " << e.message;
    EXPECT_LT(PoseError(e.X_CT, X).norm(), 1e-6) << m;
    EXPECT_LT(e.rms_reprojection_px, 1e-4) << m;
  }
  PoseEstimator est;
  const PoseEstimate e = est.Estimate(c, cam);
  ASSERT_TRUE(e.ok()) << e.message;
  EXPECT_LT(PoseError(e.X_CT, X).norm(), 1e-8);
}

}  // namespace
}  // namespace pulsevs::vision
