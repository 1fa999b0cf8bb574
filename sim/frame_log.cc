#include "sim/frame_log.h"

#include <cmath>

#include "core/error.h"
#include "io/text.h"

namespace pulsevs::sim {
namespace {

// The 21 upper-triangle entries of a covariance, row by row (empty cells without one).
void AppendCovariance(const vision::Matrix6d* P, std::string* csv) {
  for (int i = 0; i < 6; ++i) {
    for (int j = i; j < 6; ++j) {
      *csv += ',';
      if (P) *csv += io::CsvField((*P)(i, j));
    }
  }
}

// The filter's columns of a row: its outcome, pose and covariance at the frame's instant,
// and the measurement's covariance, both in the pose columns' parametrisation.
void AppendFilterColumns(const FrameRecord& f, std::string* csv) {
  const vision::Matrix6d meas = vision::ParentFrameCovariance(f.X_CsC_estimate, f.covariance);
  AppendCovariance(f.HasEstimate() ? &meas : nullptr, csv);
  *csv += ',';
  if (f.filter_received) *csv += NameOf(f.filter.outcome);
  const bool valid = f.filter_received && f.filter.valid;
  const Eigen::Vector3d t = f.filter.X.translation(), u = f.filter.X.ThetaU();
  for (int k = 0; k < 3; ++k) *csv += ',' + (valid ? io::CsvField(t[k]) : std::string());
  for (int k = 0; k < 3; ++k) *csv += ',' + (valid ? io::CsvField(u[k]) : std::string());
  const vision::Matrix6d P = vision::ParentFrameCovariance(f.filter.X, f.filter.P);
  AppendCovariance(valid ? &P : nullptr, csv);
}

// One row of frames_<mode>.csv (io::CsvField: an empty cell where a frame has no finite
// value, and no estimate where it has none).
std::string CsvRow(const FrameRecord& f, bool filtered) {
  std::string csv = std::to_string(f.index);
  auto field = [&csv](const std::string& v) {
    csv += ',';
    csv += v;
  };
  field(io::Num(f.t));
  field(NameOf(f.status));
  field(f.in_view ? "1" : "0");
  field(std::to_string(f.features_detected));
  field(io::CsvField(f.rms_reprojection_px));
  const Eigen::Vector3d t = f.X_CsC_true.translation(), u = f.X_CsC_true.ThetaU();
  for (int k = 0; k < 3; ++k) field(io::CsvField(t[k]));
  for (int k = 0; k < 3; ++k) field(io::CsvField(u[k]));
  const bool valid = f.HasEstimate();
  const Eigen::Vector3d et = f.X_CsC_estimate.translation(), eu = f.X_CsC_estimate.ThetaU();
  for (int k = 0; k < 3; ++k) field(valid ? io::CsvField(et[k]) : "");
  for (int k = 0; k < 3; ++k) field(valid ? io::CsvField(eu[k]) : "");
  if (filtered) AppendFilterColumns(f, &csv);
  csv += '\n';
  return csv;
}

// "prefix_ij" for the upper triangle, i, j in the pose columns' order.
void AppendCovarianceHeader(const char* prefix, std::string* h) {
  static const char* const kAxes[6] = {"tx", "ty", "tz", "rx", "ry", "rz"};
  for (int i = 0; i < 6; ++i) {
    for (int j = i; j < 6; ++j) *h += std::string(",") + prefix + kAxes[i] + "_" + kAxes[j];
  }
}

}  // namespace

void FrameLog::Reset(bool keep_rows, bool filtered) {
  filtered_ = filtered;
  waiting_.clear();
  filter_frames_ = corrections_ = gated_ = too_old_ = 0;
  pose_nees_ = filter_nees_ = f2t_ = f2r_ = 0.0;
  count_ = out_of_view_ = with_estimate_ = 0;
  s2t_ = s2r_ = 0.0;
  sum_dt_.setZero();
  last_ = FrameRecord{};
  rows_ = keep_rows ? std::make_unique<io::Spool>() : nullptr;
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
  } else if (rows_) {
    rows_->Append(CsvRow(f, false));
  }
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
  if (step.valid) {
    ++filter_frames_;
    filter_nees_ += vision::Nees(step.X, step.P, f->X_CsC_true);
    f2t_ += (step.X.translation() - f->X_CsC_true.translation()).squaredNorm();
    f2r_ += (f->X_CsC_true.inverse() * step.X).ThetaU().squaredNorm();
  }
  Flush(false);
}

// Writes the waiting rows the filter has received, in order (all of them: at the end).
void FrameLog::Flush(bool all) {
  while (!waiting_.empty() && (all || waiting_.front().filter_received)) {
    if (rows_) rows_->Append(CsvRow(waiting_.front(), true));
    waiting_.pop_front();
  }
}

std::unique_ptr<io::Spool> FrameLog::TakeRows() {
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
  return f;
}

std::string FrameLog::CsvHeader(bool filtered) {
  std::string h =
      "frame,t,status,in_view,features,rms_px,tx,ty,tz,rx,ry,rz,est_tx,est_ty,est_tz,est_rx,"
      "est_ry,est_rz";
  if (filtered) {
    AppendCovarianceHeader("meas_cov_", &h);
    h += ",filter,filt_tx,filt_ty,filt_tz,filt_rx,filt_ry,filt_rz";
    AppendCovarianceHeader("filt_cov_", &h);
  }
  return h + "\n";
}

}  // namespace pulsevs::sim
