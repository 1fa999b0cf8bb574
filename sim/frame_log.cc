#include "sim/frame_log.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>

#include "core/error.h"

namespace pulsevs::sim {
namespace {

constexpr double kEmpty = std::numeric_limits<double>::quiet_NaN();  // an empty cell

// The 21 upper-triangle entries of a covariance, row by row (empty cells without one).
void AppendCovariance(const vision::Matrix6d* P, std::vector<double>* cells) {
  for (int i = 0; i < 6; ++i) {
    for (int j = i; j < 6; ++j) cells->push_back(P ? (*P)(i, j) : kEmpty);
  }
}

void AppendPose(const Pose& X, bool valid, std::vector<double>* cells) {
  const Eigen::Vector3d t = X.translation(), u = X.ThetaU();
  for (int k = 0; k < 3; ++k) cells->push_back(valid ? t[k] : kEmpty);
  for (int k = 0; k < 3; ++k) cells->push_back(valid ? u[k] : kEmpty);
}

// The filter's columns of a row: its outcome, pose and covariance at the frame's instant,
// and the measurement's covariance, both in the pose columns' parametrisation.
void AppendFilterCells(const FrameRecord& f, std::vector<double>* cells) {
  const vision::Matrix6d meas = vision::ParentFrameCovariance(f.X_CsC_estimate, f.covariance);
  AppendCovariance(f.HasEstimate() ? &meas : nullptr, cells);
  cells->push_back(f.filter_received ? static_cast<double>(f.filter.outcome) : -1.0);
  const bool valid = f.filter_received && f.filter.valid;
  AppendPose(f.filter.X, valid, cells);
  const vision::Matrix6d P = vision::ParentFrameCovariance(f.filter.X, f.filter.P);
  AppendCovariance(valid ? &P : nullptr, cells);
}

// One row of frames_<mode>.csv (FrameColumns; an empty cell where a frame has no finite
// value, and no estimate where it has none).
const std::vector<double>& Cells(const FrameRecord& f, bool filtered, std::vector<double>* cells) {
  cells->clear();
  cells->push_back(f.index);
  cells->push_back(f.t);
  cells->push_back(static_cast<double>(f.status));
  cells->push_back(f.in_view ? 1.0 : 0.0);
  cells->push_back(f.features_detected);
  cells->push_back(f.rms_reprojection_px);
  AppendPose(f.X_CsC_true, true, cells);
  AppendPose(f.X_CsC_estimate, f.HasEstimate(), cells);
  if (filtered) AppendFilterCells(f, cells);
  return *cells;
}

// "prefix_ij" for the upper triangle, i, j in the pose columns' order.
void AppendCovarianceColumns(const char* prefix, std::vector<io::NumericTable::Column>* c) {
  static const char* const kAxes[6] = {"tx", "ty", "tz", "rx", "ry", "rz"};
  for (int i = 0; i < 6; ++i) {
    for (int j = i; j < 6; ++j) c->push_back({std::string(prefix) + kAxes[i] + "_" + kAxes[j]});
  }
}

}  // namespace

void FrameLog::Reset(bool keep_rows, bool filtered) {
  filtered_ = filtered;
  J_.setZero();
  X_prev_ = Pose();
  centre_sq_ = crb_t_ = crb_r_ = pcrb_t_ = pcrb_r_ = 0.0;
  centres_ = crb_frames_ = pcrb_frames_ = 0;
  waiting_.clear();
  filter_frames_ = corrections_ = gated_ = too_old_ = initialised_ = 0;
  pose_nees_ = filter_nees_ = f2t_ = f2r_ = 0.0;
  count_ = out_of_view_ = with_estimate_ = 0;
  s2t_ = s2r_ = 0.0;
  sum_dt_.setZero();
  last_ = FrameRecord{};
  rows_ = keep_rows ? std::make_unique<io::NumericTable>(Columns(filtered)) : nullptr;
}

void FrameLog::Add(const FrameRecord& f) {
  ++count_;
  out_of_view_ += f.in_view ? 0 : 1;
  if (f.HasEstimate()) {
    const Eigen::Vector3d dt = f.X_CsC_estimate.translation() - f.X_CsC_true.translation();
    s2t_ += dt.squaredNorm();
    s2r_ += (f.X_CsC_true.inverse() * f.X_CsC_estimate).ThetaU().squaredNorm();
    sum_dt_ += dt;
    ++with_estimate_;
    if (filtered_) pose_nees_ += vision::Nees(f.X_CsC_estimate, f.covariance, f.X_CsC_true);
  }
  last_ = f;
  if (filtered_) {
    waiting_.push_back(f);
    Bound(&waiting_.back());
  } else if (rows_) {
    rows_->AppendRow(Cells(f, false, &cells_));
  }
}

namespace {

// The translation and rotation traces of a unit-noise information's inverse (0, 0 if singular).
std::pair<double, double> BoundTraces(const vision::Matrix6d& J) {
  const Eigen::LDLT<vision::Matrix6d> ldlt(J);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0.0)) return {0.0, 0.0};
  const vision::Matrix6d C = ldlt.solve(vision::Matrix6d::Identity());
  return {C.topLeftCorner<3, 3>().trace(), C.bottomRightCorner<3, 3>().trace()};
}

}  // namespace

// The bounds at frame f (in frame order): its own CRB and the posterior CRB of the frames so
// far, both for a unit pixel noise (scaled by σ_c² in FilterFields).
void FrameLog::Bound(FrameRecord* f) {
  if (count_ > 1) {  // the information moves with the true camera: ε_k = Ad(Δ⁻¹) ε_{k−1}
    const vision::Matrix6d A = vision::Adjoint(X_prev_.inverse() * f->X_CsC_true);
    J_ = A.transpose() * J_ * A;
  }
  X_prev_ = f->X_CsC_true;
  if (f->centres > 0) {
    centre_sq_ += f->centre_sq_error_px2;
    centres_ += f->centres;
    J_ += f->information;
    std::tie(f->crb_t, f->crb_r) = BoundTraces(f->information);
    crb_t_ += f->crb_t;
    crb_r_ += f->crb_r;
    ++crb_frames_;
  }
  std::tie(f->pcrb_t, f->pcrb_r) = BoundTraces(J_);
}

FrameRecord* FrameLog::Waiting(int index) {
  for (FrameRecord& f : waiting_) {
    if (f.index == index) return &f;
  }
  return nullptr;
}

void FrameLog::Received(int index, const vision::FilterStep& step) {
  FrameRecord* f = Waiting(index);
  PULSEVS_CHECK(f != nullptr);
  f->filter_received = true;
  f->filter = step;
  corrections_ += step.outcome == vision::FilterOutcome::kCorrected ? 1 : 0;
  gated_ += step.outcome == vision::FilterOutcome::kGated ? 1 : 0;
  too_old_ += step.outcome == vision::FilterOutcome::kTooOld ? 1 : 0;
  initialised_ += step.outcome == vision::FilterOutcome::kInitialised ? 1 : 0;
  if (step.valid) {
    ++filter_frames_;
    filter_nees_ += vision::Nees(step.X, step.P, f->X_CsC_true);
    f2t_ += (step.X.translation() - f->X_CsC_true.translation()).squaredNorm();
    f2r_ += (f->X_CsC_true.inverse() * step.X).ThetaU().squaredNorm();
    if (f->pcrb_t > 0.0) {
      pcrb_t_ += f->pcrb_t;
      pcrb_r_ += f->pcrb_r;
      ++pcrb_frames_;
    }
  }
  Flush(false);
}

// Writes the waiting rows the filter has received, in order (all of them: at the end).
void FrameLog::Flush(bool all) {
  while (!waiting_.empty() && (all || waiting_.front().filter_received)) {
    if (rows_) rows_->AppendRow(Cells(waiting_.front(), true, &cells_));
    waiting_.pop_front();
  }
}

std::unique_ptr<io::NumericTable> FrameLog::TakeRows() {
  Flush(true);
  return std::move(rows_);
}

const FrameRecord& FrameLog::back() const {
  PULSEVS_CHECK(count_ > 0);
  return last_;
}

std::vector<std::pair<std::string, double>> FrameLog::PoseErrorFields() const {
  const int n = with_estimate_;
  if (n == 0) return {};
  return {{"pose_error_rms_m", std::sqrt(s2t_ / n)},
          {"pose_error_rms_rad", std::sqrt(s2r_ / n)},
          {"pose_bias_m", (sum_dt_ / n).norm()}};
}

std::vector<std::pair<std::string, double>> FrameLog::FilterFields() const {
  std::vector<std::pair<std::string, double>> f;
  if (with_estimate_ > 0) f.emplace_back("pose_nees_mean", pose_nees_ / with_estimate_);
  f.emplace_back("filter_frames", filter_frames_);
  if (filter_frames_ > 0) {
    f.emplace_back("filter_nees_mean", filter_nees_ / filter_frames_);
    f.emplace_back("filter_error_rms_m", std::sqrt(f2t_ / filter_frames_));
    f.emplace_back("filter_error_rms_rad", std::sqrt(f2r_ / filter_frames_));
  }
  f.emplace_back("filter_corrections", corrections_);
  f.emplace_back("filter_gated", gated_);
  f.emplace_back("filter_too_old", too_old_);
  f.emplace_back("filter_reinitialised", std::max(0, initialised_ - 1));
  if (centres_ == 0 || crb_frames_ == 0) return f;
  const double s2 = centre_sq_ / (2.0 * centres_);  // σ_c², per axis
  f.emplace_back("centre_error_px", std::sqrt(s2));
  f.emplace_back("pose_crb_rms_m", std::sqrt(s2 * crb_t_ / crb_frames_));
  f.emplace_back("pose_crb_rms_rad", std::sqrt(s2 * crb_r_ / crb_frames_));
  if (pcrb_frames_ > 0) {
    f.emplace_back("filter_pcrb_rms_m", std::sqrt(s2 * pcrb_t_ / pcrb_frames_));
    f.emplace_back("filter_pcrb_rms_rad", std::sqrt(s2 * pcrb_r_ / pcrb_frames_));
  }
  return f;
}

std::vector<io::NumericTable::Column> FrameLog::Columns(bool filtered) {
  using Kind = io::NumericTable::Kind;
  std::vector<io::NumericTable::Column> c = {
      {"frame", Kind::kInteger},
      {"t"},
      {"status", Kind::kName, EnumNamesByValue<FrameStatus>()},
      {"in_view", Kind::kInteger},
      {"features", Kind::kInteger},
      {"rms_px"}};
  for (const char* n : {"tx", "ty", "tz", "rx", "ry", "rz", "est_tx", "est_ty", "est_tz", "est_rx",
                        "est_ry", "est_rz"}) {
    c.push_back({n});
  }
  if (filtered) {
    AppendCovarianceColumns("meas_cov_", &c);
    c.push_back({"filter", Kind::kName, EnumNamesByValue<vision::FilterOutcome>()});
    for (const char* n : {"filt_tx", "filt_ty", "filt_tz", "filt_rx", "filt_ry", "filt_rz"}) {
      c.push_back({n});
    }
    AppendCovarianceColumns("filt_cov_", &c);
  }
  return c;
}

}  // namespace pulsevs::sim
