#include "vision/pose_study.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <sstream>

#include "core/error.h"
#include "vision/pose_estimator.h"

namespace pulsevs::vision {

namespace {
constexpr double kDeg = M_PI / 180.0;

std::string Fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// A number, or `missing` where the row has no value for it (no pose, no bound): the outputs
// hold no NaN or inf, and the row's status says why a cell is empty.
std::string Cell(bool valid, const char* f, double v, const char* missing) {
  return valid && std::isfinite(v) ? Fmt(f, v) : std::string(missing);
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}
}  // namespace

PoseStudyCase NamedStudyPose(const std::string& name) {
  if (name == "fronto") return {name, Pose::FromTranslationThetaU({0, 0, 0.3}, {0, 0, 0})};
  if (name == "desired") return {name, Pose::FromTranslationThetaU({0, 0, 0.5}, {0, 0, 0})};
  if (name == "tilted") {
    return {name,
            Pose::FromTranslationThetaU({0.03, -0.02, 0.55}, Eigen::Vector3d(30, -20, 10) * kDeg)};
  }
  throw InputError("pose '" + name +
                   "': expected 'tilted', 'fronto', 'desired' or tx,ty,tz,rx,ry,rz");
}

std::string PoseStudyOptions::Validate() const {
  std::ostringstream os;
  if (target.features.size() < 4) {
    os << "target '" << target.name << "' has " << target.features.size() << " features, need >= 4";
  } else if (const std::string c = camera.Validate(); !c.empty()) {
    os << "camera: " << c;
  } else if (poses.empty()) {
    os << "no poses";
  } else if (sigmas_px.empty()) {
    os << "no sigmas";
  } else if (trials < 2) {
    os << "trials must be >= 2, got " << trials;
  } else if (estimator != "ours" && estimator != "opencv-iterative" &&
             estimator != "opencv-sqpnp" && estimator != "opencv-ippe") {
    os << "estimator must be ours, opencv-iterative, opencv-sqpnp or opencv-ippe, got '"
       << estimator << "'";
  } else {
    for (double s : sigmas_px) {
      // Below 1e-6 px, sigma^2 loses the estimator's weights to underflow long before 1e-300;
      // above 1e3 px the noise is larger than any image.
      if (!(s >= kMinSigmaPx && s <= kMaxSigmaPx)) {
        os << "sigma must be in [" << kMinSigmaPx << ", " << kMaxSigmaPx << "] px, got " << s;
        return os.str();
      }
    }
    for (const auto& p : poses) {
      for (const auto& f : target.features) {
        if (!((p.X_CT * f.p_TF_T).z() > 0.0)) {
          os << "pose '" << p.name << "' puts target points behind the camera";
          return os.str();
        }
      }
    }
  }
  return os.str();
}

void PoseStudyAccumulator::AddPose(const Vector6d& e, const Matrix6d& cov, double flip_deg,
                                   PoseStudyRow* row) {
  if (e.tail<3>().norm() > flip_deg * kDeg) ++row->flips;
  errors_.push_back(e);
  if (cov.trace() > 0.0) {
    pred_sum_ += cov;
    pred_rot_ += std::sqrt(cov.bottomRightCorner<3, 3>().trace());
    pred_trans_ += std::sqrt(cov.topLeftCorner<3, 3>().trace());
    ++npred_;
  }
}

void PoseStudyAccumulator::Finish(const std::vector<Eigen::Vector3d>& pts,
                                  const PinholeCamera& camera, const Pose& X_CT,
                                  double crb_sigma_px, PoseStudyRow* row) {
  Matrix6d emp = Matrix6d::Zero();
  Vector6d mean = Vector6d::Zero();
  for (const auto& e : errors_) {
    emp += e * e.transpose();
    mean += e;
  }
  if (!errors_.empty()) {
    emp /= static_cast<double>(errors_.size());
    mean /= static_cast<double>(errors_.size());
  }
  row->empirical_cov = emp;
  row->mean_error = mean;
  row->rms_rot_deg = std::sqrt(emp.bottomRightCorner<3, 3>().trace()) / kDeg;
  row->rms_trans_mm = std::sqrt(emp.topLeftCorner<3, 3>().trace()) * 1e3;
  Matrix6d crb;
  row->status = errors_.empty() ? "no_pose" : "no_crb";
  if (crb_sigma_px > 0.0 && CramerRaoCovariance(pts, camera, X_CT, crb_sigma_px, &crb)) {
    if (!errors_.empty()) row->status = "ok";
    row->crb_cov = crb;
    row->crb_rot_deg = std::sqrt(crb.bottomRightCorner<3, 3>().trace()) / kDeg;
    row->crb_trans_mm = std::sqrt(crb.topLeftCorner<3, 3>().trace()) * 1e3;
    row->ratio_rot = row->rms_rot_deg / row->crb_rot_deg;
    row->ratio_trans = row->rms_trans_mm / row->crb_trans_mm;
  }
  if (npred_ > 0) {
    row->mean_pred_cov = pred_sum_ / npred_;
    row->pred_rot_deg = pred_rot_ / npred_ / kDeg;
    row->pred_trans_mm = pred_trans_ / npred_ * 1e3;
    if (row->rms_rot_deg > 0.0) row->pred_ratio_rot = row->pred_rot_deg / row->rms_rot_deg;
    if (row->rms_trans_mm > 0.0) row->pred_ratio_trans = row->pred_trans_mm / row->rms_trans_mm;
    const Matrix6d spread = emp - mean * mean.transpose();
    const double sd_rot = std::sqrt(std::max(0.0, spread.bottomRightCorner<3, 3>().trace()));
    const double sd_trans = std::sqrt(std::max(0.0, spread.topLeftCorner<3, 3>().trace()));
    if (sd_rot > 0.0) row->pred_ratio_sd_rot = row->pred_rot_deg * kDeg / sd_rot;
    if (sd_trans > 0.0) row->pred_ratio_sd_trans = row->pred_trans_mm * 1e-3 / sd_trans;
  }
  if (!times_.empty()) {
    std::nth_element(times_.begin(), times_.begin() + times_.size() / 2, times_.end());
    row->median_us = times_[times_.size() / 2];
  }
}

std::vector<PoseStudyRow> RunPoseStudy(const PoseStudyOptions& options) {
  if (const std::string err = options.Validate(); !err.empty()) throw InputError(err);
  const std::vector<Eigen::Vector3d> pts = options.target.Points();
  const std::size_t n = pts.size();
  PoseEstimator ours;
  std::vector<PoseStudyRow> rows;
  std::vector<Correspondence> corr(n);
  for (std::size_t ip = 0; ip < options.poses.size(); ++ip) {
    const PoseStudyCase& pc = options.poses[ip];
    std::vector<Eigen::Vector2d> clean(n);
    for (std::size_t i = 0; i < n; ++i) {
      clean[i] = options.camera.ToPixel(ProjectNormalized(pc.X_CT * pts[i]));
    }
    for (std::size_t is = 0; is < options.sigmas_px.size(); ++is) {
      const double sigma = options.sigmas_px[is];
      std::seed_seq seq{static_cast<std::uint32_t>(options.seed),
                        static_cast<std::uint32_t>(options.seed >> 32),
                        static_cast<std::uint32_t>(ip), static_cast<std::uint32_t>(is)};
      std::mt19937_64 rng(seq);
      std::normal_distribution<double> noise(0.0, sigma);
      PoseStudyRow row;
      row.pose = pc.name;
      row.sigma_px = sigma;
      row.centre_sigma_px = sigma;
      row.pred_centre_sigma_px = sigma;
      row.estimator = options.estimator;
      row.trials = options.trials;
      PoseStudyAccumulator acc;
      for (int t = 0; t < options.trials; ++t) {
        for (std::size_t i = 0; i < n; ++i) {
          corr[i].p_T = pts[i];
          corr[i].sigma_px = sigma;
          corr[i].feature_index = static_cast<int>(i);
          const double du = noise(rng);
          const double dv = noise(rng);
          corr[i].uv = clean[i] + Eigen::Vector2d(du, dv);
        }
        const auto t0 = std::chrono::steady_clock::now();
        PoseEstimate est =
            options.estimator == "ours"
                ? ours.Estimate(corr, options.camera)
                : EstimatePoseOpenCv(options.estimator.substr(7), corr, options.camera);
        const auto t1 = std::chrono::steady_clock::now();
        acc.AddTime(std::chrono::duration<double, std::micro>(t1 - t0).count());
        if (est.status != Status::kOk && est.status != Status::kAmbiguous) {
          ++row.failures;
          continue;
        }
        if (est.status == Status::kAmbiguous) ++row.ambiguous;
        acc.AddPose(PoseError(est.X_CT, pc.X_CT), est.covariance, options.flip_deg, &row);
      }
      acc.Finish(pts, options.camera, pc.X_CT, sigma, &row);
      rows.push_back(row);
    }
  }
  return rows;
}

std::string PoseStudyCsv(const std::vector<PoseStudyRow>& rows) {
  std::string s =
      "pose,sigma_px,estimator,rms_rot_deg,rms_trans_mm,crb_rot_deg,crb_trans_mm,ratio_rot,"
      "ratio_trans,flips,median_us,failures,status,centre_sigma_px,pred_rot_deg,pred_trans_mm,"
      "pred_ratio_rot,pred_ratio_trans,pred_centre_sigma_px,pred_ratio_sd_rot,pred_ratio_sd_"
      "trans\n";
  for (const auto& r : rows) {
    const bool pose = r.status != "no_pose", crb = r.status != "no_crb";
    const bool has_pred = r.pred_rot_deg > 0.0;
    s += CsvField(r.pose) + "," + Fmt("%.17g", r.sigma_px) + "," + r.estimator + "," +
         Cell(pose, "%.17g", r.rms_rot_deg, "") + "," + Cell(pose, "%.17g", r.rms_trans_mm, "") +
         "," + Cell(crb, "%.17g", r.crb_rot_deg, "") + "," +
         Cell(crb, "%.17g", r.crb_trans_mm, "") + "," +
         Cell(pose && crb, "%.17g", r.ratio_rot, "") + "," +
         Cell(pose && crb, "%.17g", r.ratio_trans, "") + "," + std::to_string(r.flips) + "," +
         Fmt("%.3f", r.median_us) + "," + std::to_string(r.failures) + "," + r.status + "," +
         Fmt("%.17g", r.centre_sigma_px) + "," + Cell(has_pred, "%.17g", r.pred_rot_deg, "") + "," +
         Cell(has_pred, "%.17g", r.pred_trans_mm, "") + "," +
         Cell(r.pred_ratio_rot > 0.0, "%.17g", r.pred_ratio_rot, "") + "," +
         Cell(r.pred_ratio_trans > 0.0, "%.17g", r.pred_ratio_trans, "") + "," +
         Fmt("%.17g", r.pred_centre_sigma_px) + "," +
         Cell(r.pred_ratio_sd_rot > 0.0, "%.17g", r.pred_ratio_sd_rot, "") + "," +
         Cell(r.pred_ratio_sd_trans > 0.0, "%.17g", r.pred_ratio_sd_trans, "") + "\n";
  }
  return s;
}

std::string PoseStudyMarkdown(const std::vector<PoseStudyRow>& rows) {
  std::string s =
      "| pose | σ px | estimator | RMS rot ° | RMS trans mm | CRB rot ° | CRB trans mm | "
      "ratio rot | ratio trans | flips | pred σ rot ° | pred σ trans mm | pred/RMS rot | "
      "pred/RMS trans | median µs | centre σ px | pred centre σ px | pred/SD rot | pred/SD trans "
      "|\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : rows) {
    const bool has_pred = r.pred_rot_deg > 0.0;
    const bool pose = r.status != "no_pose", crb = r.status != "no_crb";
    s += "| " + r.pose + " | " + Fmt("%.2g", r.sigma_px) + " | " + r.estimator + " | " +
         Cell(pose, "%.4f", r.rms_rot_deg, "–") + " | " + Cell(pose, "%.4f", r.rms_trans_mm, "–") +
         " | " + Cell(crb, "%.4f", r.crb_rot_deg, "–") + " | " +
         Cell(crb, "%.4f", r.crb_trans_mm, "–") + " | " +
         Cell(pose && crb, "%.3f", r.ratio_rot, "–") + " | " +
         Cell(pose && crb, "%.3f", r.ratio_trans, "–") + " | " + std::to_string(r.flips) +
         (r.failures ? " (+" + std::to_string(r.failures) + " failed)" : "") + " | " +
         Cell(has_pred, "%.4f", r.pred_rot_deg, "–") + " | " +
         Cell(has_pred, "%.4f", r.pred_trans_mm, "–") + " | " +
         Cell(r.pred_ratio_rot > 0.0, "%.2f", r.pred_ratio_rot, "–") + " | " +
         Cell(r.pred_ratio_trans > 0.0, "%.2f", r.pred_ratio_trans, "–") + " | " +
         Fmt("%.1f", r.median_us) + " | " + Fmt("%.4f", r.centre_sigma_px) + " | " +
         Fmt("%.4f", r.pred_centre_sigma_px) + " | " +
         Cell(r.pred_ratio_sd_rot > 0.0, "%.2f", r.pred_ratio_sd_rot, "–") + " | " +
         Cell(r.pred_ratio_sd_trans > 0.0, "%.2f", r.pred_ratio_sd_trans, "–") + " |\n";
  }
  return s;
}

}  // namespace pulsevs::vision
