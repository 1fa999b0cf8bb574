#pragma once
// The frames of a run through images, logged as they come. The summary's figures are kept as
// counts and sums, the last frame in memory, and frames_<mode>.csv's rows (when asked for) are
// kept as numbers, spilled to disk: a run's memory does not grow with its length (10⁸ ticks
// are 2.5·10⁶ frames).
#include <Eigen/Core>
#include <array>
#include <deque>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/enum_names.h"
#include "core/pose.h"
#include "io/numeric_table.h"
#include "vision/pipeline.h"
#include "vision/pose_filter.h"

namespace pulsevs::sim {

// Per-frame outcome codes (Measurement::status): the vision pipeline's statuses, with the
// same codes and names (vision::Status's table), and a frame dropped before detection.
enum class FrameStatus {
  kOk = static_cast<int>(vision::Status::kOk),
  kTooFewFeatures = static_cast<int>(vision::Status::kTooFewFeatures),
  kAmbiguous = static_cast<int>(vision::Status::kAmbiguous),
  kLost = static_cast<int>(vision::Status::kLost),
  kFailed = static_cast<int>(vision::Status::kFailed),
  kDropped,
};
constexpr FrameStatus FromVision(vision::Status s) { return static_cast<FrameStatus>(s); }
constexpr auto EnumNames(FrameStatus) {
  return ExtendNames(vision::EnumNames(vision::Status{}), &FromVision,
                     std::to_array<EnumName<FrameStatus>>({{FrameStatus::kDropped, "dropped"}}));
}

struct FrameRecord {
  int index = 0;
  double t = 0.0;
  FrameStatus status = FrameStatus::kOk;
  Pose X_CsC_true, X_CsC_estimate;  // estimate valid unless status is lost/failed/dropped
  int features_detected = 0;
  double rms_reprojection_px = 0.0;
  // Every feature (disc included, by its radius) projects inside the image at the true pose.
  bool in_view = true;
  // With a pose filter: the measurement's covariance (body frame of X_C*C, vision/
  // pose_filter.h; valid with an estimate) and the filter at the frame's instant, once the
  // filter has received the frame (latency_frames later).
  vision::Matrix6d covariance = vision::Matrix6d::Zero();
  bool filter_received = false;
  vision::FilterStep filter;
  // For the bounds (with a filter, a pinhole camera and an estimate): the Fisher information
  // of the frame's centres about X_C*C's body error at the true pose, for a unit pixel noise
  // (Hᵀ H), and the squared pixel errors of its centres against their true projections.
  vision::Matrix6d information = vision::Matrix6d::Zero();
  double centre_sq_error_px2 = 0.0;
  int centres = 0;
  // Filled by the log: the unit-noise bounds' translation and rotation traces at this frame
  // (the posterior CRB of all frames so far, and this frame's own CRB).
  double pcrb_t = 0.0, pcrb_r = 0.0, crb_t = 0.0, crb_r = 0.0;
  // Whether the frame has an estimate (ok or ambiguous).
  bool HasEstimate() const {
    return status == FrameStatus::kOk || status == FrameStatus::kAmbiguous;
  }
};

class FrameLog {
 public:
  // Starts a new run's log; `keep_rows`: keep frames_<mode>.csv's rows; `filtered`: the
  // rows carry the measurement's and the filter's covariances, each written once the filter
  // has received its frame (Received), or at TakeRows.
  void Reset(bool keep_rows, bool filtered = false);
  void Add(const FrameRecord& f);
  // The frame `index` still waiting for the filter (null if it is not).
  FrameRecord* Waiting(int index);
  // The filter has received frame `index` (Waiting): its step is recorded and the rows
  // complete by now are written.
  void Received(int index, const vision::FilterStep& step);

  int size() const { return count_; }
  bool empty() const { return count_ == 0; }
  int out_of_view() const { return out_of_view_; }
  const FrameRecord& back() const;  // the last frame (not empty())
  // pose_error_rms_m (RMS of |p_est − p_true|), pose_error_rms_rad (RMS of the angle of
  // R_trueᵀ R_est) and pose_bias_m (|mean of p_est − p_true|), over the frames with an
  // estimate; empty if there is none.
  std::vector<std::pair<std::string, double>> PoseErrorFields() const;
  // With a filter: pose_nees_mean (the measurements' NEES against their covariance, over the
  // frames with an estimate), filter_nees_mean and filter_error_rms_m, _rad (the filter at
  // each received frame's instant against the true pose then, over the frames where it had
  // an estimate), filter_frames (those frames), filter_corrections, filter_gated (outliers
  // refused; the outlier that re-initialises the filter counts), filter_too_old (captured
  // before the filter's anchor), filter_reinitialised (PoseFilterOptions::reinit_after_gated); with
  // the frames' information (FrameRecord::information): centre_error_px (σ_c, the RMS per axis of
  // the centres against their true projections, the run's pixel noise), pose_crb_rms_m, _rad (each
  // frame's Cramér–Rao bound at σ_c, RMS over the frames with an estimate) and
  // filter_pcrb_rms_m, _rad (the posterior CRB of all frames so far with the camera's motion
  // known exactly, J_k = Ad(Δ)ᵀ J_{k−1} Ad(Δ) + H_kᵀH_k/σ_c², Δ the true motion between frames:
  // Tichavský et al. 1998 with a deterministic motion; RMS over the filter's frames). It is
  // the free-flying camera's bound, and a lower bound wherever the motion is less known (a
  // filter with process noise, a carried camera): knowing the motion cannot hurt.
  std::vector<std::pair<std::string, double>> FilterFields() const;

  // frames_<mode>.csv's columns (`filtered`: with the filter's columns).
  static std::vector<io::NumericTable::Column> Columns(bool filtered = false);
  // The rows kept since Reset (null unless keep_rows), handed over.
  std::unique_ptr<io::NumericTable> TakeRows();

 private:
  int count_ = 0, out_of_view_ = 0, with_estimate_ = 0;
  double s2t_ = 0.0, s2r_ = 0.0;
  Eigen::Vector3d sum_dt_ = Eigen::Vector3d::Zero();
  FrameRecord last_;
  std::unique_ptr<io::NumericTable> rows_;
  std::vector<double> cells_;  // a row being filled
  // The filter's share (Reset's `filtered`).
  void Flush(bool all);
  bool filtered_ = false;
  std::deque<FrameRecord> waiting_;
  int filter_frames_ = 0, corrections_ = 0, gated_ = 0, too_old_ = 0, initialised_ = 0;
  double pose_nees_ = 0.0, filter_nees_ = 0.0, f2t_ = 0.0, f2r_ = 0.0;
  void Bound(FrameRecord* f);
  vision::Matrix6d J_ = vision::Matrix6d::Zero();  // unit-noise posterior information
  Pose X_prev_;                                    // the previous frame's true pose
  double centre_sq_ = 0.0, crb_t_ = 0.0, crb_r_ = 0.0, pcrb_t_ = 0.0, pcrb_r_ = 0.0;
  int centres_ = 0, crb_frames_ = 0, pcrb_frames_ = 0;
};

}  // namespace pulsevs::sim
