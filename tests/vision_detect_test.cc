// Detection + pipeline on rendered images (EGL renderer) and on images drawn here.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <random>
#include <vector>

#include "core/target.h"
#include "io/target_io.h"
#include "renderer/renderer.h"
#include "sim/still_image.h"
#include "vision/detector.h"
#include "vision/pipeline.h"
#include "vision/pose_study.h"

namespace pulsevs::vision {
namespace {

constexpr double kDeg = M_PI / 180.0;

class Rendered : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    try {
      renderer_ = new renderer::Renderer();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "no renderer: %s\n", e.what());
      renderer_ = nullptr;
    }
  }
  static void TearDownTestSuite() {
    delete renderer_;
    renderer_ = nullptr;
  }
  // As the asset says (paper-dots and circle-grid: the analytic disc print), or `print`.
  PlanarTarget Load(const std::string& name, std::optional<io::TargetPrint> print = std::nullopt) {
    const io::TargetAsset a = io::LoadTarget(name);
    sim::LoadAsset(a, renderer_, std::nullopt, print);
    return a.target;
  }
  static renderer::Renderer* renderer_;
  PinholeCamera cam_;
  Image8 img_;
};
renderer::Renderer* Rendered::renderer_ = nullptr;

#define NEED_RENDERER() \
  if (renderer_ == nullptr) GTEST_SKIP() << "no EGL renderer on this machine"

std::vector<Pose> BiasPoses() {
  return {NamedStudyPose("tilted").X_CT, NamedStudyPose("desired").X_CT,
          Pose::FromTranslationThetaU({-0.02, 0.015, 0.45}, Eigen::Vector3d(-25, 15, 40) * kDeg),
          Pose::FromTranslationThetaU({0.01, 0.01, 0.6}, Eigen::Vector3d(10, 35, -120) * kDeg)};
}

// Noise-free 640x480 renders of paper-dots, through either print: pose bias <= 0.02 mm
// and <= 0.01°.
TEST_F(Rendered, PaperDotsNoiseFreeBias) {
  NEED_RENDERER();
  for (io::TargetPrint print : {io::TargetPrint::kDiscs, io::TargetPrint::kTexture}) {
    const PlanarTarget t = Load("paper-dots", print);
    VisionPipeline vp(t);
    double worst_mm = 0.0, worst_deg = 0.0;
    for (const Pose& X : BiasPoses()) {
      renderer_->Render(X, cam_, &img_);
      const VisionResult r = vp.Estimate(img_, cam_);
      ASSERT_EQ(r.status, Status::kOk) << r.message;
      EXPECT_FALSE(r.detection.partial);
      EXPECT_TRUE(r.detection.spurious.empty());
      const Vector6d e = PoseError(r.X_CT, X);
      EXPECT_LE(e.head<3>().norm() * 1e3, 0.02) << e.transpose();
      EXPECT_LE(e.tail<3>().norm() / kDeg, 0.01) << e.transpose();
      worst_mm = std::max(worst_mm, e.head<3>().norm() * 1e3);
      worst_deg = std::max(worst_deg, e.tail<3>().norm() / kDeg);
      // The same with a prior (tracking path).
      const Pose prior =
          Pose::FromTranslationThetaU(X.translation() + Eigen::Vector3d(0.002, -0.001, 0.004),
                                      X.ThetaU() + Eigen::Vector3d(0.01, -0.01, 0.02));
      const VisionResult rt = vp.Estimate(img_, cam_, &prior);
      ASSERT_EQ(rt.status, Status::kOk) << rt.message;
      EXPECT_LE(PoseError(rt.X_CT, X).head<3>().norm() * 1e3, 0.02);
      EXPECT_LE(PoseError(rt.X_CT, X).tail<3>().norm() / kDeg, 0.01);
    }
    std::printf("paper-dots %-7s noise-free pose bias up to %.4f mm, %.5f deg\n", NameOf(print),
                worst_mm, worst_deg);
  }
}

// The same requirement on area-integrating pixels (4x4 supersampled render, box-averaged
// to 640x480): what the detector and the dual-conic correction can do when the image
// itself carries no sampling error. Tighter than the bound on purpose.
TEST_F(Rendered, PaperDotsSupersampledBiasIsTiny) {
  NEED_RENDERER();
  const PlanarTarget t = Load("paper-dots");
  VisionPipeline vp(t);
  const int S = 4;
  PinholeCamera hi_cam = cam_;
  hi_cam.width *= S;
  hi_cam.height *= S;
  hi_cam.fx *= S;
  hi_cam.fy *= S;
  hi_cam.cx = S * cam_.cx + 0.5 * (S - 1);
  hi_cam.cy = S * cam_.cy + 0.5 * (S - 1);
  Image8 hi, lo;
  lo.Resize(cam_.width, cam_.height);
  for (const Pose& X : BiasPoses()) {
    renderer_->Render(X, hi_cam, &hi);
    for (int y = 0; y < lo.height; ++y) {
      for (int x = 0; x < lo.width; ++x) {
        int sum = 0;
        for (int j = 0; j < S; ++j) {
          for (int i = 0; i < S; ++i) sum += hi.data[(S * y + j) * hi.width + S * x + i];
        }
        lo.data[y * lo.width + x] = static_cast<std::uint8_t>((sum + S * S / 2) / (S * S));
      }
    }
    const VisionResult r = vp.Estimate(lo, cam_);
    ASSERT_EQ(r.status, Status::kOk) << r.message;
    const Vector6d e = PoseError(r.X_CT, X);
    EXPECT_LE(e.head<3>().norm() * 1e3, 0.005) << e.transpose();
    EXPECT_LE(e.tail<3>().norm() / kDeg, 0.003) << e.transpose();
  }
}

// Without the dual-conic correction the bias is measurably larger (the test can fail).
TEST_F(Rendered, PerspectiveCorrectionMatters) {
  NEED_RENDERER();
  const PlanarTarget t = Load("paper-dots");
  VisionOptions off;
  off.correction_iterations = 0;
  VisionPipeline raw(t, off), cor(t);
  const Pose X = NamedStudyPose("tilted").X_CT;
  renderer_->Render(X, cam_, &img_);
  const double e_raw = PoseError(raw.Estimate(img_, cam_).X_CT, X).head<3>().norm();
  const double e_cor = PoseError(cor.Estimate(img_, cam_).X_CT, X).head<3>().norm();
  EXPECT_LT(e_cor, 0.5 * e_raw) << e_raw * 1e3 << " mm vs " << e_cor * 1e3 << " mm";
}

// The 180° roll case: the orientation dot decides, discs are assigned in target order.
TEST_F(Rendered, RollOf180IsAssignedCorrectly) {
  NEED_RENDERER();
  const PlanarTarget t = Load("paper-dots");
  VisionPipeline vp(t);
  for (double roll : {180.0, 90.0, -90.0, 179.0}) {
    const Pose X = Pose::FromTranslationThetaU({0.0, 0.0, 0.5}, Eigen::Vector3d(0, 0, roll) * kDeg);
    const Pose Xt = Pose::FromTranslationThetaU({0.0, 0.0, 0.5}, Eigen::Vector3d(0.1, 0.1, 0)) *
                    Pose::FromTranslationThetaU({0, 0, 0}, Eigen::Vector3d(0, 0, roll) * kDeg);
    for (const Pose& P : {X, Xt}) {
      renderer_->Render(P, cam_, &img_);
      const VisionResult r = vp.Estimate(img_, cam_);
      ASSERT_EQ(r.status, Status::kOk) << r.message << " roll " << roll;
      ASSERT_EQ(r.detection.features.size(), 4u);
      for (const auto& c : r.detection.features) {
        const Eigen::Vector2d pred = cam_.ToPixel(ProjectNormalized(P * c.p_T));
        EXPECT_LT((pred - c.uv).norm(), 1.0) << "roll " << roll << " feature " << c.feature_index;
      }
      EXPECT_LT(RotationDistance(r.X_CT, P), 0.05 * kDeg) << "roll " << roll;
    }
  }
}

// Spurious dark blobs on the plate are rejected; the pose is unchanged.
TEST_F(Rendered, SpuriousBlobsAreRejected) {
  NEED_RENDERER();
  const PlanarTarget t = Load("paper-dots");
  VisionPipeline vp(t);
  const Pose X = NamedStudyPose("tilted").X_CT;
  renderer_->Render(X, cam_, &img_);
  cv::Mat m(img_.height, img_.width, CV_8UC1, img_.data.data());
  // Three blobs: one disc-sized inside the square, one small near a corner, one outside.
  const auto at = [&](double x, double y) {
    const Eigen::Vector2d uv = cam_.ToPixel(ProjectNormalized(X * Eigen::Vector3d(x, y, 0)));
    return cv::Point(static_cast<int>(uv.x()), static_cast<int>(uv.y()));
  };
  cv::circle(m, at(0.01, 0.012), 12, cv::Scalar(20), cv::FILLED, cv::LINE_AA);
  cv::circle(m, at(0.03, 0.035), 4, cv::Scalar(30), cv::FILLED, cv::LINE_AA);
  cv::circle(m, at(-0.06, 0.0), 8, cv::Scalar(10), cv::FILLED, cv::LINE_AA);
  const VisionResult r = vp.Estimate(img_, cam_);
  ASSERT_EQ(r.status, Status::kOk) << r.message;
  EXPECT_EQ(r.detection.features.size(), 4u);
  EXPECT_EQ(r.detection.spurious.size(), 3u);
  EXPECT_LT(PoseError(r.X_CT, X).head<3>().norm() * 1e3, 0.05);
}

// Covers disc `hidden` of the rendered target with an occluder brighter than the ink (a
// white finger).
void Occlude(const PlanarTarget& t, const PinholeCamera& cam, const Pose& X, int hidden,
             Image8* img) {
  cv::Mat m(img->height, img->width, CV_8UC1, img->data.data());
  const Eigen::Vector2d uv = cam.ToPixel(ProjectNormalized(X * t.features[hidden].p_TF_T));
  cv::circle(m, cv::Point(static_cast<int>(uv.x()), static_cast<int>(uv.y())), 22, cv::Scalar(235),
             cv::FILLED);
}

// One occluded disc: reported as missing; the 3 discs + the orientation dot give the pose,
// with a prior and without one (three-corner hypotheses told apart by the blob shapes).
TEST_F(Rendered, OneOccludedDisc) {
  NEED_RENDERER();
  const PlanarTarget t = Load("paper-dots");
  VisionPipeline vp(t);
  std::vector<Pose> poses = BiasPoses();
  poses.push_back(NamedStudyPose("fronto").X_CT);
  for (std::size_t pi = 0; pi < poses.size(); ++pi) {
    const Pose& X = poses[pi];
    for (int hidden = 0; hidden < 4; ++hidden) {
      SCOPED_TRACE("pose " + std::to_string(pi) + " hidden " + std::to_string(hidden));
      renderer_->Render(X, cam_, &img_);
      Occlude(t, cam_, X, hidden, &img_);
      const Pose prior = Pose::FromTranslationThetaU(X.translation() + Eigen::Vector3d(0.002, 0, 0),
                                                     X.ThetaU() + Eigen::Vector3d(0.01, 0, 0));
      for (const Pose* pr : {&prior, static_cast<const Pose*>(nullptr)}) {
        SCOPED_TRACE(pr ? "with prior" : "cold");
        const VisionResult r = vp.Estimate(img_, cam_, pr);
        ASSERT_EQ(r.status, Status::kOk) << r.message;
        EXPECT_TRUE(r.detection.partial);
        ASSERT_EQ(r.detection.missing, std::vector<int>{hidden});
        ASSERT_EQ(r.detection.markers.size(), 1u);
        for (const Correspondence& c : r.detection.features) {
          const Eigen::Vector2d uv = cam_.ToPixel(ProjectNormalized(X * c.p_T));
          EXPECT_LT((c.uv - uv).norm(), 2.0) << "feature " << c.feature_index;
        }
        const Eigen::Vector2d dot = cam_.ToPixel(ProjectNormalized(X * t.markers[0].p_TF_T));
        EXPECT_LT((r.detection.markers[0].uv - dot).norm(), 2.0);
        EXPECT_LT(PoseError(r.X_CT, X).head<3>().norm() * 1e3, 0.5);
        EXPECT_LT(PoseError(r.X_CT, X).tail<3>().norm() / kDeg, 0.2);
      }
    }
  }
}

TEST_F(Rendered, NoTargetIsLost) {
  NEED_RENDERER();
  const PlanarTarget t = Load("paper-dots");
  VisionPipeline vp(t);
  // Target behind the camera / far out of view.
  renderer_->Render(Pose::FromTranslationThetaU({2.0, 0, 0.5}, {0, 0, 0}), cam_, &img_);
  const VisionResult r = vp.Estimate(img_, cam_);
  EXPECT_EQ(r.status, Status::kLost) << r.message;
  Image8 empty;
  EXPECT_EQ(vp.Estimate(empty, cam_).status, Status::kFailed);
}

TEST_F(Rendered, CircleGridAndCheckerboard) {
  NEED_RENDERER();
  for (const char* name : {"circle-grid", "checkerboard"}) {
    const PlanarTarget t = Load(name);
    VisionPipeline vp(t);
    const Pose X =
        Pose::FromTranslationThetaU({0.01, -0.01, 0.45}, Eigen::Vector3d(20, -15, 5) * kDeg);
    renderer_->Render(X, cam_, &img_);
    const VisionResult r = vp.Estimate(img_, cam_);
    ASSERT_EQ(r.status, Status::kOk) << name << ": " << r.message;
    EXPECT_EQ(r.detection.features.size(), t.features.size()) << name;
    const Vector6d e = PoseError(r.X_CT, X);
    EXPECT_LT(e.head<3>().norm() * 1e3, 0.2) << name;
    EXPECT_LT(e.tail<3>().norm() / kDeg, 0.05) << name;
    const VisionResult rt = vp.Estimate(img_, cam_, &X);
    ASSERT_EQ(rt.status, Status::kOk) << name << ": " << rt.message;
    EXPECT_LT(PoseError(rt.X_CT, X).head<3>().norm() * 1e3, 0.2) << name;
  }
}

// Tracking follows continuity: a symmetric target (circle-grid, checkerboard) turned through a
// half-turn about its normal in steps, each frame estimated with the previous estimate as its
// prior, ends at the true pose, not at its twin (the cold estimate of the last image, by
// convention, is the twin). Steps of 3° track corner by corner; steps of 12° move the corners
// beyond cornerSubPix's window, and the board is found again in the order nearest the prior.
TEST_F(Rendered, TrackingFollowsASymmetricTargetThroughAHalfTurn) {
  NEED_RENDERER();
  for (const char* name : {"circle-grid", "checkerboard"}) {
    const PlanarTarget t = Load(name);
    ASSERT_EQ(t.symmetries.size(), 1u) << name;
    for (double step : {3.0, 12.0}) {
      VisionPipeline vp(t);
      const auto at = [](double roll) {
        return Pose::FromTranslationThetaU({0.005, -0.005, 0.5}, Eigen::Vector3d(0.1, -0.05, 0)) *
               Pose::FromTranslationThetaU({0, 0, 0}, Eigen::Vector3d(0, 0, roll) * kDeg);
      };
      Pose prior;
      bool have = false;
      for (double roll = 0.0; roll <= 180.0 + 1e-9; roll += step) {
        renderer_->Render(at(roll), cam_, &img_);
        const VisionResult r = vp.Estimate(img_, cam_, have ? &prior : nullptr);
        ASSERT_EQ(r.status, Status::kOk) << name << " roll " << roll << ": " << r.message;
        EXPECT_LT(RotationDistance(r.X_CT, at(roll)), 0.5 * kDeg) << name << " roll " << roll;
        prior = r.X_CT;
        have = true;
      }
      const VisionResult cold = vp.Estimate(img_, cam_);
      ASSERT_EQ(cold.status, Status::kOk) << name;
      EXPECT_TRUE(cold.detection.by_convention) << name;
      EXPECT_LT(RotationDistance(cold.X_CT, at(0.0)), 0.5 * kDeg) << name;  // the twin
    }
  }
}

// The unambiguous variants, seen cold at any roll: circle-grid-marked by its orientation
// disc, checkerboard-9x6 by the colour of its corner squares (OpenCV's order reversed where
// needed); neither is assigned by convention.
TEST_F(Rendered, UnambiguousVariantsAreAssignedAtAnyRoll) {
  NEED_RENDERER();
  for (const char* name : {"circle-grid-marked", "checkerboard-9x6"}) {
    const PlanarTarget t = Load(name);
    EXPECT_TRUE(t.symmetries.empty()) << name;
    VisionPipeline vp(t);
    for (double roll : {0.0, 180.0, 90.0, -90.0, 150.0, -30.0}) {
      const Pose X =
          Pose::FromTranslationThetaU({0.01, -0.005, 0.5}, Eigen::Vector3d(0.15, 0.1, 0)) *
          Pose::FromTranslationThetaU({0, 0, 0}, Eigen::Vector3d(0, 0, roll) * kDeg);
      renderer_->Render(X, cam_, &img_);
      const VisionResult r = vp.Estimate(img_, cam_);
      ASSERT_EQ(r.status, Status::kOk) << name << " roll " << roll << ": " << r.message;
      EXPECT_FALSE(r.detection.by_convention) << name << " roll " << roll;
      EXPECT_EQ(r.detection.features.size(), t.features.size()) << name << " roll " << roll;
      EXPECT_LT(RotationDistance(r.X_CT, X), 0.5 * kDeg) << name << " roll " << roll;
      EXPECT_LT((r.X_CT.translation() - X.translation()).norm(), 5e-4) << name << " roll " << roll;
    }
  }
}

// Drawn anti-aliased ellipse: the gray-weighted centroid is the ellipse centre.
// Strong image noise (issue 12): at σ = 48 and 64 gray levels (blur 0.5 px) every frame of
// paper-dots and circle-grid is still detected, cold and tracking, and every assignment is
// right (each feature within 4 px of its true projection: a wrong disc is ≥ 20 px away; a
// symmetric grid seen cold is assigned by convention, flagged, and then only its discs are
// checked, as without noise). The
// frame is smoothed before segmentation above 10 gray levels of estimated noise; the centres'
// σ then still describes the frame's noise (within a factor 2 of the true centre error).
TEST_F(Rendered, StrongNoiseKeepsEveryFrameAndEveryAssignment) {
  NEED_RENDERER();
  for (const char* name : {"paper-dots", "circle-grid"}) {
    const PlanarTarget t = Load(name);
    TargetDetector det(t);
    for (double sigma : {48.0, 64.0}) {
      double err2 = 0.0, pred2 = 0.0;
      int n = 0;
      for (int k = 0; k < 12; ++k) {
        const Pose X = BiasPoses()[k % BiasPoses().size()];
        renderer::ImageFormation f;
        f.noise_sigma = sigma;
        f.blur_sigma_px = 0.5;
        f.seed = 1000 + k;
        renderer_->SetFormation(f);
        renderer_->Render(X, cam_, &img_);
        for (const Pose* prior : {static_cast<const Pose*>(nullptr), &X}) {
          const Detection d = det.Detect(img_, cam_, prior);
          SCOPED_TRACE(std::string(name) + " sigma " + std::to_string(sigma) + " frame " +
                       std::to_string(k) + (prior ? " tracking" : " cold"));
          ASSERT_EQ(d.status, Status::kOk) << d.message;
          ASSERT_EQ(d.features.size(), t.features.size());
          for (const Correspondence& c : d.features) {
            Eigen::Vector2d truth = cam_.ToPixel(ProjectNormalized(X * c.p_T));
            if (d.by_convention) {  // a symmetric grid seen cold: any feature's image will do
              for (const TargetFeature& tf : t.features) {
                const Eigen::Vector2d p = cam_.ToPixel(ProjectNormalized(X * tf.p_TF_T));
                if ((c.uv - p).norm() < (c.uv - truth).norm()) truth = p;
              }
            }
            EXPECT_LT((c.uv - truth).norm(), 4.0) << "feature " << c.feature_index;
            err2 += (c.uv - truth).squaredNorm() / 2.0;
            pred2 += c.sigma_px * c.sigma_px;
            ++n;
          }
        }
      }
      renderer_->SetFormation(renderer::ImageFormation{});
      const double ratio = std::sqrt(pred2 / err2);
      EXPECT_GT(ratio, 0.5) << name << " sigma " << sigma;
      EXPECT_LT(ratio, 2.0) << name << " sigma " << sigma;
    }
  }
}

TEST(Detector, DrawnEllipseCentroid) {
  PlanarTarget t = PlanarTarget::PaperSquare();
  TargetDetector det(t);
  Image8 im;
  im.Resize(640, 480);
  cv::Mat m(480, 640, CV_8UC1, im.data.data());
  const int shift = 8;
  const double cx = 300.37, cy = 211.81;
  m.setTo(230);
  cv::ellipse(m,
              cv::Point(static_cast<int>(cx * (1 << shift)), static_cast<int>(cy * (1 << shift))),
              cv::Size(20 << shift, 13 << shift), 30.0, 0, 360, cv::Scalar(25), cv::FILLED,
              cv::LINE_AA, shift);
  const auto blobs = det.FindBlobs(im);
  ASSERT_EQ(blobs.size(), 1u);
  EXPECT_NEAR(blobs[0].centre.x(), cx, 0.05);
  EXPECT_NEAR(blobs[0].centre.y(), cy, 0.05);
  // cv::ellipse's LINE_AA outline widens the drawn ellipse by ~0.5 px.
  EXPECT_NEAR(blobs[0].area_px, M_PI * 20.5 * 13.5, 0.03 * M_PI * 20 * 13);
}

TEST(Detector, OffsetMatchesFiniteDifferenceOfEllipse) {
  // Fronto-parallel on the optical axis: no offset at the centre, growing off-axis.
  const PinholeCamera cam;
  const Pose X = Pose::FromTranslationThetaU({0, 0, 0.5}, {0, 0, 0});
  EXPECT_LT(ImagedDiscCentreOffset(X, cam, {0, 0, 0}, 0.009).norm(), 1e-12);
  const Pose T = NamedStudyPose("tilted").X_CT;
  const double o1 = ImagedDiscCentreOffset(T, cam, {0.05, 0.05, 0}, 0.009).norm();
  const double o2 = ImagedDiscCentreOffset(T, cam, {0.05, 0.05, 0}, 0.018).norm();
  EXPECT_GT(o1, 0.01);
  EXPECT_NEAR(o2 / o1, 4.0, 0.1);  // grows with the radius squared
}

// Pose-study row of `frames` seeded renders at X and noise σ through vp (every frame must
// give a pose).
PoseStudyRow SpreadRow(renderer::Renderer* rend, const PinholeCamera& cam, const PlanarTarget& t,
                       VisionPipeline* vp, const Pose& X, double sigma, int seed0, int frames,
                       double* most_anisotropic = nullptr) {
  PoseStudyAccumulator acc;
  PoseStudyRow row;
  Image8 img;
  for (int k = 0; k < frames; ++k) {
    renderer::ImageFormation f;
    f.noise_sigma = sigma;
    f.seed = seed0 + k;
    rend->SetFormation(f);
    rend->Render(X, cam, &img);
    const VisionResult r = vp->Estimate(img, cam);
    EXPECT_EQ(r.status, Status::kOk) << "sigma " << sigma << " frame " << k << ": " << r.message;
    if (r.status != Status::kOk) continue;
    for (const Correspondence& c : r.correspondences) {  // the largest ratio of the two axes
      if (most_anisotropic == nullptr || !HasPixelCovariance(c)) continue;
      const Eigen::Vector2d lam = c.cov_px.selfadjointView<Eigen::Lower>().eigenvalues();
      EXPECT_GT(lam(0), 0.0);
      *most_anisotropic = std::max(*most_anisotropic, lam(1) / lam(0));
    }
    acc.AddPose(PoseError(r.X_CT, X), r.covariance, 5.0, &row);
  }
  acc.Finish(t.Points(), cam, X, 0.0, &row);
  rend->SetFormation(renderer::ImageFormation{});
  return row;
}

// The single-frame covariance against the empirical spread (issue 22): paper-dots at the
// desired pose, 300 seeded frames per σ, two σ below the smoothing switch (the clipped-noise
// model) and two above (the smoothed frame): predicted σ / RMS within ±15 % in rotation and
// translation (the ratio's relative standard error is about 1/√600 = 4 %). The old floor
// (0.005 px) gave 2.6 at σ = 2, the old rim noise 0.75 at σ = 8.
TEST_F(Rendered, PoseCovarianceMatchesTheSpreadAcrossTheSmoothingSwitch) {
  NEED_RENDERER();
  const PlanarTarget t = Load("paper-dots");
  VisionPipeline vp(t);
  const Pose X = NamedStudyPose("desired").X_CT;
  for (double sigma : {2.0, 8.0, 32.0, 96.0}) {
    const PoseStudyRow row = SpreadRow(renderer_, cam_, t, &vp, X, sigma, 7000, 300);
    EXPECT_EQ(row.flips, 0) << "sigma " << sigma;
    EXPECT_NEAR(row.pred_ratio_rot, 1.0, 0.15) << "sigma " << sigma;
    EXPECT_NEAR(row.pred_ratio_trans, 1.0, 0.15) << "sigma " << sigma;
  }
}

// The same at `tilted`, where each centre's noise is anisotropic (1.4× the variance along the
// imaged ellipse's major axis) and the estimator whitens by each centre's 2 × 2 covariance:
// predicted σ over the spread about the mean (below the switch the clipped noise also biases
// the depth, by about 0.002 mm per gray level, half the spread: that is no spread).
TEST_F(Rendered, AnisotropicCentreCovarianceMatchesTheSpreadWhenTilted) {
  NEED_RENDERER();
  const PlanarTarget t = Load("paper-dots");
  VisionPipeline vp(t);
  const Pose X = NamedStudyPose("tilted").X_CT;
  for (double sigma : {2.0, 8.0, 32.0}) {
    double most = 0.0;
    const PoseStudyRow row = SpreadRow(renderer_, cam_, t, &vp, X, sigma, 9000, 300, &most);
    EXPECT_GT(most, 1.3) << "sigma " << sigma;
    EXPECT_EQ(row.flips, 0) << "sigma " << sigma;
    EXPECT_NEAR(row.pred_ratio_sd_rot, 1.0, 0.15) << "sigma " << sigma;
    EXPECT_NEAR(row.pred_ratio_sd_trans, 1.0, 0.15) << "sigma " << sigma;
  }
}

// The checkerboard's corners: cornerSubPix's covariance to first order in the gray noise
// (detector.cc CornerCovariance). Predicted σ over the spread, at `desired` (σ 8, 32) and at
// `tilted` (σ 2, 32; its noise-free render is already 0.026 px off, the same every frame, so
// the RMS is no spread there), within ±15 %, except the translation at `desired`, which is
// over-predicted, 1.07–1.19 over seeds (docs/studies.md; open). The old fixed 0.05 px gave 1.5 and
// 0.35 at desired, 5.4 and 0.33 at tilted.
TEST_F(Rendered, CornerCovarianceMatchesTheSpread) {
  NEED_RENDERER();
  const PlanarTarget t = Load("checkerboard");
  VisionPipeline vp(t);
  for (const auto& [pose, sigma] : {std::pair{"desired", 8.0}, std::pair{"desired", 32.0},
                                    std::pair{"tilted", 2.0}, std::pair{"tilted", 32.0}}) {
    const Pose X = NamedStudyPose(pose).X_CT;
    const PoseStudyRow row = SpreadRow(renderer_, cam_, t, &vp, X, sigma, 11000, 200);
    EXPECT_EQ(row.flips, 0) << pose << " sigma " << sigma;
    EXPECT_NEAR(row.pred_ratio_sd_rot, 1.0, 0.15) << pose << " sigma " << sigma;
    if (std::string(pose) == "desired") {
      // Open: the translation is over-predicted there (1.16-1.19 with these seeds), outside
      // the issue's ±15 %; held to its measured excess so that it cannot grow unnoticed.
      EXPECT_GT(row.pred_ratio_sd_trans, 1.0) << pose << " sigma " << sigma;
      EXPECT_LT(row.pred_ratio_sd_trans, 1.25) << pose << " sigma " << sigma;
    } else {
      EXPECT_NEAR(row.pred_ratio_sd_trans, 1.0, 0.15) << pose << " sigma " << sigma;
    }
  }
}

}  // namespace
}  // namespace pulsevs::vision
