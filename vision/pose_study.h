#pragma once
// Monte Carlo study of planar pose estimators on synthetic projections with Gaussian pixel
// noise, against the Cramér–Rao bound (the engine of `pulsevs pose-study`).
//
// For each (pose, σ) cell: the target's feature points are projected at the true X_CT,
// i.i.d. N(0, σ²) noise is added to u and v, and the estimator is run `trials` times.
// Errors use the δ parametrisation of pose_estimator.h. A trial whose rotation error
// exceeds `flip_deg` is a flip; flips are counted and included in the RMS errors (no
// truncation of the error distribution); failed trials (no pose) are counted and excluded.
// Each cell draws from its own std::mt19937_64 seeded by (seed, pose index, σ index), so a
// cell's numbers do not depend on which other cells are run. Timing is wall clock.
#include <cstdint>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/pose.h"
#include "core/target.h"

namespace pulsevs::vision {

struct PoseStudyCase {
  std::string name;
  Pose X_CT;
};

// The named defaults: "fronto" X_CT = (I, (0, 0, 0.3)); "tilted" θu = (30°, −20°, 10°)
// with the plate centre at (0.03, −0.02, 0.55); "desired" X_CT = (I, (0, 0, 0.5)), the paper's
// desired pose, where the 0.1 m square at σ = 1 px is outside the linear (CRB) regime.
PoseStudyCase NamedStudyPose(const std::string& name);  // throws InputError if unknown

// Pixel noise accepted by a pose study (see Validate).
inline constexpr double kMinSigmaPx = 1e-6;
inline constexpr double kMaxSigmaPx = 1e3;

struct PoseStudyOptions {
  PlanarTarget target = PlanarTarget::PaperSquare();
  PinholeCamera camera = PinholeCamera::Default640x480();
  std::vector<PoseStudyCase> poses;
  std::vector<double> sigmas_px = {0.1, 0.5, 1.0};
  int trials = 1000;
  std::uint64_t seed = 1;
  std::string estimator = "ours";  // ours | opencv-iterative | opencv-sqpnp | opencv-ippe
  double flip_deg = 5.0;
  std::string Validate() const;
};

struct PoseStudyRow {
  std::string pose;
  double sigma_px = 0.0;
  std::string estimator;
  int trials = 0;
  double rms_rot_deg = 0.0, rms_trans_mm = 0.0;
  double crb_rot_deg = 0.0, crb_trans_mm = 0.0;
  double ratio_rot = 0.0, ratio_trans = 0.0;
  int flips = 0;
  int failures = 0;   // no pose returned
  int ambiguous = 0;  // status kAmbiguous (pose still scored)
  // "ok"; "no_pose": every trial failed (no RMS, no ratio); "no_crb": the Cramér–Rao bound
  // is singular at this pose (no CRB, no ratio). Missing cells are "–" (markdown) or empty
  // (CSV), never NaN.
  std::string status = "ok";
  // The σ of the image points the estimator saw (px): the study's σ for synthetic points,
  // the detector's empirical centre error for rendered images (0: none measured).
  double centre_sigma_px = 0.0;
  // The σ the estimator was told for its image points (px, RMS over trials and points): the
  // study's σ for synthetic points, the detector's predicted centre σ for rendered images.
  double pred_centre_sigma_px = 0.0;
  // Mean over trials of the covariance-predicted σ (sqrt of the block trace); 0 if the
  // estimator gives no covariance.
  double pred_rot_deg = 0.0, pred_trans_mm = 0.0;
  // pred_* / rms_* (0 where either is missing): 1 for an honest covariance.
  double pred_ratio_rot = 0.0, pred_ratio_trans = 0.0;
  // pred_* over the spread about the mean error (the RMS less the mean: a bias that grows with
  // the noise, such as the clip's, is not spread); 0 where either is missing.
  double pred_ratio_sd_rot = 0.0, pred_ratio_sd_trans = 0.0;
  // Empirical covariance of δ over the trials with a pose (about the true pose) and mean
  // predicted covariance, for consistency checks.
  Eigen::Matrix<double, 6, 6> empirical_cov = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 6> mean_pred_cov = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 6> crb_cov = Eigen::Matrix<double, 6, 6>::Zero();
  Vector6d mean_error = Vector6d::Zero();
  double median_us = 0.0;
};

// The statistics of one row, shared by the synthetic and the rendered studies: add every
// trial's outcome, then Finish() fills the row (RMS, CRB and ratios, predicted σ, median
// time).
class PoseStudyAccumulator {
 public:
  // A trial with a pose: its error (PoseError) and the predicted covariance (zero if the
  // estimator gives none). Counts a flip when the rotation error exceeds flip_deg.
  void AddPose(const Vector6d& error, const Eigen::Matrix<double, 6, 6>& predicted_cov,
               double flip_deg, PoseStudyRow* row);
  void AddTime(double us) { times_.push_back(us); }
  // crb_sigma_px: the isotropic pixel noise of the bound (<= 0: no bound).
  void Finish(const std::vector<Eigen::Vector3d>& p_T, const PinholeCamera& camera,
              const Pose& X_CT, double crb_sigma_px, PoseStudyRow* row);

 private:
  std::vector<Vector6d> errors_;
  std::vector<double> times_;
  Eigen::Matrix<double, 6, 6> pred_sum_ = Eigen::Matrix<double, 6, 6>::Zero();
  double pred_rot_ = 0.0, pred_trans_ = 0.0;
  int npred_ = 0;
};

// Throws InputError on invalid options.
std::vector<PoseStudyRow> RunPoseStudy(const PoseStudyOptions& options);

std::string PoseStudyCsv(const std::vector<PoseStudyRow>& rows);
std::string PoseStudyMarkdown(const std::vector<PoseStudyRow>& rows);

}  // namespace pulsevs::vision
