#include "studies/rendered_pose_study.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "io/camera_io.h"
#include "io/target_io.h"
#include "renderer/renderer.h"
#include "sim/still_image.h"
#include "studies/stats.h"
#include "vision/pipeline.h"
#include "vision/pose_estimator.h"

namespace pulsevs::studies {

using sim::LoadAsset;

io::TargetAsset LoadImageAsset(const std::string& name) {
  if (name == "paper-square") {
    throw InputError("--target paper-square has no image asset; use paper-dots with --rendered");
  }
  return io::LoadTarget(name);
}

PlanarTarget LoadStudyTarget(const std::string& name) {
  if (name == "paper-square") return PlanarTarget::PaperSquare();
  return io::LoadTarget(name).target;
}

namespace {

struct TrialEstimate {
  bool ok = false;
  Pose X;
  vision::Matrix6d cov = vision::Matrix6d::Zero();
  std::vector<vision::Correspondence> used;
};

// One trial's pose: our pipeline ("ours"), or OpenCV's solver named after "opencv-".
TrialEstimate EstimateTrial(const std::string& estimator, const PinholeCamera& camera,
                            const Image8& img, vision::VisionPipeline* pipe,
                            vision::TargetDetector* detector) {
  TrialEstimate t;
  if (estimator == "ours") {
    const vision::VisionResult r = pipe->Estimate(img, camera);
    t.ok = r.status == vision::Status::kOk || r.status == vision::Status::kAmbiguous;
    t.X = r.X_CT;
    t.cov = r.covariance;
    t.used = r.correspondences;
    return t;
  }
  const vision::Detection d = detector->Detect(img, camera);
  if (d.status != vision::Status::kOk) return t;
  const vision::PoseEstimate e =
      vision::EstimatePoseOpenCv(estimator.substr(7), d.features, camera);
  t.ok = e.status == vision::Status::kOk;
  t.X = e.X_CT;
  t.used = d.features;
  return t;
}

// Adds the squared errors of the centres used (against their true projections) and their
// predicted variances, per axis, to *err2 and *pred2; *n counts the axes.
void AddCentres(const std::vector<vision::Correspondence>& used, const PinholeCamera& camera,
                const Pose& X_CT, double* err2, double* pred2, int* n) {
  for (const auto& c : used) {
    const Eigen::Vector2d p = camera.ToPixel(ProjectNormalized(X_CT * c.p_T));
    *err2 += (c.uv - p).squaredNorm();
    *pred2 += 2.0 * c.sigma_px * c.sigma_px;
    *n += 2;
  }
}

}  // namespace

std::string RunRenderedPoseStudy(const vision::PoseStudyOptions& o, const std::string& target_name,
                                 const std::string& format) {
  if (const std::string e = o.Validate(); !e.empty()) throw InputError(e);
  const io::TargetAsset asset = LoadImageAsset(target_name);
  renderer::Renderer rend;
  LoadAsset(asset, &rend);
  vision::VisionPipeline pipe(asset.target);
  vision::TargetDetector detector(asset.target);
  const std::vector<Eigen::Vector3d> pts = asset.target.Points();
  std::vector<vision::PoseStudyRow> rows;
  Image8 img;
  for (std::size_t ip = 0; ip < o.poses.size(); ++ip) {
    const vision::PoseStudyCase& pc = o.poses[ip];
    std::vector<double> sig = {0.0};
    sig.insert(sig.end(), o.sigmas_px.begin(), o.sigmas_px.end());
    for (std::size_t is = 0; is < sig.size(); ++is) {
      renderer::ImageFormation f;
      f.noise_sigma = sig[is];
      const int trials = sig[is] == 0.0 ? 1 : o.trials;
      vision::PoseStudyRow row;
      row.pose = pc.name;
      row.sigma_px = sig[is];
      row.estimator = o.estimator;
      row.trials = trials;
      vision::PoseStudyAccumulator acc;
      double centre_ss = 0.0, pred_ss = 0.0;
      int centre_n = 0;
      for (int t = 0; t < trials; ++t) {
        f.seed = o.seed * 1000003ULL + ip * 10007ULL + is * 101ULL + static_cast<std::uint64_t>(t);
        rend.SetFormation(f);
        rend.Render(pc.X_CT, o.camera, &img);
        const auto t0 = std::chrono::steady_clock::now();
        const TrialEstimate est = EstimateTrial(o.estimator, o.camera, img, &pipe, &detector);
        const auto t1 = std::chrono::steady_clock::now();
        acc.AddTime(std::chrono::duration<double, std::micro>(t1 - t0).count());
        if (!est.ok) {
          ++row.failures;
          continue;
        }
        AddCentres(est.used, o.camera, pc.X_CT, &centre_ss, &pred_ss, &centre_n);
        acc.AddPose(vision::PoseError(est.X, pc.X_CT), est.cov, o.flip_deg, &row);
      }
      // The bound at the detector's empirical centre noise (none on noise-free renders).
      const double centre_sigma = centre_n > 0 ? std::sqrt(centre_ss / centre_n) : 0.0;
      row.centre_sigma_px = centre_sigma;
      row.pred_centre_sigma_px = centre_n > 0 ? std::sqrt(pred_ss / centre_n) : 0.0;
      acc.Finish(pts, o.camera, pc.X_CT, sig[is] > 0.0 ? centre_sigma : 0.0, &row);
      // The noise-free row's RMS is the bias: no ratio to a covariance.
      if (sig[is] == 0.0) {
        row.pred_ratio_rot = row.pred_ratio_trans = 0.0;
        row.pred_ratio_sd_rot = row.pred_ratio_sd_trans = 0.0;
      }
      rows.push_back(row);
    }
  }
  if (format == "csv") return vision::PoseStudyCsv(rows);
  return "Rendered images (" + asset.target.name +
         "); σ is the gray-level noise; σ = 0 rows are noise-free renders (RMS = bias); CRB at "
         "the detector's empirical centre noise.\n\n" +
         vision::PoseStudyMarkdown(rows);
}

}  // namespace pulsevs::studies
