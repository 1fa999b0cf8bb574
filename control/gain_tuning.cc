#include "control/gain_tuning.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.h"

namespace pulsevs::control {

std::string GainTuningOptions::Validate() const {
  std::ostringstream os;
  os.precision(17);
  if (!std::isfinite(lambda) || lambda <= 0.0) {
    os << "lambda must be finite and positive, got " << lambda;
  } else if (!std::isfinite(e_final) || e_final <= 0.0) {
    os << "e_final must be finite and positive, got " << e_final;
  } else if (!std::isfinite(ts) || ts <= 0.0) {
    os << "ts must be finite and positive, got " << ts;
  } else if (lambda * ts >= 1.0) {
    os << "lambda * ts must be below 1 for the discrete model to converge, got " << lambda * ts;
  } else if (resolution < 1) {
    os << "the duty resolution T̄/Ts must be at least 1, got " << resolution;
  }
  return os.str();
}

GainTuning TuneGains(double e_v0, double e_w0, const GainTuningOptions& o) {
  const std::string problem = o.Validate();
  if (!problem.empty()) throw InputError("gain tuning: " + problem);
  if (!(std::isfinite(e_v0) && e_v0 >= 0.0 && std::isfinite(e_w0) && e_w0 >= 0.0)) {
    std::ostringstream os;
    os << "gain tuning: initial error norms must be finite and non-negative, got e_v0=" << e_v0
       << " e_w0=" << e_w0;
    throw InputError(os.str());
  }
  GainTuning g;
  g.e_v0 = e_v0;
  g.e_w0 = e_w0;
  g.lambda = o.lambda;
  const int M = o.resolution;
  g.pulses_v = g.pulses_w = M;
  const bool v_is_max = e_v0 >= e_w0;
  const double e_max = v_is_max ? e_v0 : e_w0;
  const double e_min = v_is_max ? e_w0 : e_v0;
  if (e_max <= o.e_final) return g;  // already converged: N = 0

  const double q = 1.0 - o.lambda * o.ts;
  g.n_real = std::log(o.e_final / e_max) / std::log(q);
  if (!(g.n_real <= kMaxRunTicks)) {
    std::ostringstream os;  // 6 digits: the values as a person wrote them
    os << "gain tuning: eq. 15 gives N = " << g.n_real << " ticks for lambda = " << o.lambda
       << " 1/s, ts = " << o.ts << " s, e_final = " << o.e_final << ", more than the "
       << kMaxRunTicks << " a run may have (raise lambda or e_final)";
    throw InputError(os.str());
  }
  g.n_ticks = static_cast<int>(std::ceil(g.n_real - 1e-9));
  double w = 0.0;
  if (e_min > o.e_final) {
    w = (1.0 - std::pow(o.e_final / e_min, 1.0 / g.n_ticks)) / (o.lambda * o.ts);
  }
  double scaled = w * M;
  switch (o.quantization) {
    case Quantization::kNearest:
      scaled = std::round(scaled);
      break;
    case Quantization::kFloor:
      scaled = std::floor(scaled + 1e-9);
      break;
    case Quantization::kCeil:
      scaled = std::ceil(scaled - 1e-9);
      break;
  }
  const int n = std::clamp(static_cast<int>(scaled), 1, M);
  if (v_is_max) {
    g.weight_w = w;
    g.pulses_w = n;
  } else {
    g.weight_v = w;
    g.pulses_v = n;
  }
  g.duty_v = static_cast<double>(g.pulses_v) / M;
  g.duty_w = static_cast<double>(g.pulses_w) / M;
  return g;
}

}  // namespace pulsevs::control
