#pragma once
// Summary statistics of timings for the bench commands.
#include <algorithm>
#include <cmath>
#include <vector>

namespace pulsevs::studies {

// The q-quantile (0 ≤ q ≤ 1) of v with linear interpolation between order statistics
// (q = 0.5: the median, the mean of the middle two for an even count); 0 if v is empty.
inline double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const std::size_t i = static_cast<std::size_t>(std::floor(pos));
  const std::size_t k = std::min(i + 1, v.size() - 1);
  return v[i] + (pos - static_cast<double>(i)) * (v[k] - v[i]);
}

}  // namespace pulsevs::studies
