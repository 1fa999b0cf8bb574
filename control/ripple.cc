#include "control/ripple.h"

#include <algorithm>
#include <stdexcept>

#include "core/error.h"

namespace pulsevs::control {

void RippleAccumulator::Add(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  if (!a.allFinite() || !b.allFinite()) return;
  const double d = (a - b).norm();
  ++samples_;
  sum_ += d;
  delta_ = std::max(delta_, d);
}

RippleIndices RippleAccumulator::Result(double divisor) const {
  PULSEVS_CHECK(divisor > 0.0);
  RippleIndices r;
  r.samples = samples_;
  r.delta = delta_;
  r.epsilon = sum_ / divisor;
  return r;
}

RippleIndices Ripple(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b,
                     double divisor) {
  RippleAccumulator acc;
  const std::size_t n = std::min(a.size(), b.size());
  for (std::size_t i = 0; i < n; ++i) acc.Add(a[i], b[i]);
  return acc.Result(divisor);
}

}  // namespace pulsevs::control
