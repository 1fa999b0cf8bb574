#include "control/band_rms.h"

#include <cmath>
#include <sstream>

#include "core/error.h"

namespace pulsevs::control {

std::string HighPassRms::Options::Validate() const {
  if (std::isfinite(cutoff_hz) && std::isfinite(sample_hz) && cutoff_hz > 0.0 &&
      cutoff_hz < 0.5 * sample_hz) {
    return "";
  }
  std::ostringstream os;
  os << "high-pass: expected 0 < cutoff_hz < sample_hz / 2, got cutoff_hz " << cutoff_hz
     << ", sample_hz " << sample_hz;
  return os.str();
}

HighPassRms::HighPassRms(const Options& o) {
  if (const std::string p = o.Validate(); !p.empty()) throw InputError(p);
  const double w0 = 2.0 * M_PI * o.cutoff_hz / o.sample_hz;
  const double c = std::cos(w0), s = std::sin(w0);
  const double q[2] = {1.0 / (2.0 * std::cos(M_PI / 8.0)),
                       1.0 / (2.0 * std::cos(3.0 * M_PI / 8.0))};
  for (int k = 0; k < 2; ++k) {
    const double alpha = s / (2.0 * q[k]);
    const double a0 = 1.0 + alpha;
    stage_[k].b0 = 0.5 * (1.0 + c) / a0;
    stage_[k].b1 = -(1.0 + c) / a0;
    stage_[k].b2 = stage_[k].b0;
    stage_[k].a1 = -2.0 * c / a0;
    stage_[k].a2 = (1.0 - alpha) / a0;
  }
}

void HighPassRms::Add(const Eigen::Ref<const Eigen::VectorXd>& x) {
  PULSEVS_CHECK(x.size() >= 1 && x.size() <= 6 && (dims_ == 0 || x.size() == dims_));
  if (dims_ == 0) {
    dims_ = static_cast<int>(x.size());
    // Steady state of a constant x₀ at the first stage's input: y = 0 (b0 + b1 + b2 = 0),
    // z2 = b2 x₀, z1 = (b1 + b2) x₀; the second stage then sees zeros.
    for (int i = 0; i < dims_; ++i) {
      z_[i] = {(stage_[0].b1 + stage_[0].b2) * x[i], stage_[0].b2 * x[i], 0.0, 0.0};
    }
  }
  double sq = 0.0;
  for (int i = 0; i < dims_; ++i) {
    double v = x[i];
    for (int k = 0; k < 2; ++k) {
      const Biquad& b = stage_[k];
      double& z1 = z_[i][2 * k];
      double& z2 = z_[i][2 * k + 1];
      const double y = b.b0 * v + z1;
      z1 = b.b1 * v - b.a1 * y + z2;
      z2 = b.b2 * v - b.a2 * y;
      v = y;
    }
    sq += v * v;
  }
  sum_sq_ += sq;
  ++n_;
}

double HighPassRms::Rms() const {
  return n_ > 0 ? std::sqrt(sum_sq_ / static_cast<double>(n_)) : 0.0;
}

}  // namespace pulsevs::control
