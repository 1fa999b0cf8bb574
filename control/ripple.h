#pragma once
// Ripple indices (paper eq. 20–21): the distance in the normalized image plane between
// the centre p of the visual features in a modulated run and in the gain-tuning run, at
// matching instants, d_i = ‖p_i − p_i,GAIN‖.
//  - Literal (as eq. 20–21 read): samples at the end of each control tick t = i·Ts,
//    i = 1…N; ε = Σ d_i / N, Δ = max d_i.
//  - Table convention (reproduces the published tables): PWM sampled every tick, PFM once
//    per pulse period at t = (j + k/n)·T̄, k = 1…n; ε = Σ d_i / ⌊N/M⌋ (completed vision
//    periods), Δ = max d_i.
#include <Eigen/Core>
#include <cstddef>
#include <cstdio>
#include <vector>

#include "core/spill_buffer.h"

namespace pulsevs::control {

struct RippleIndices {
  double epsilon = 0.0;  // ε, mean-type index
  double delta = 0.0;    // Δ, maximum distance
  int samples = 0;
};

// ε = Σ d_i / divisor, Δ = max d_i over min(a.size(), b.size()) samples. divisor > 0.
// Pairs with a non-finite coordinate (no estimate yet) are skipped.
RippleIndices Ripple(const std::vector<Eigen::Vector2d>& p_modulated,
                     const std::vector<Eigen::Vector2d>& p_gain, double divisor);

// The same indices accumulated pair by pair as a run produces them (the same sum, in the
// same order, as Ripple()), so a run's memory does not grow with its length.
class RippleAccumulator {
 public:
  void Add(const Eigen::Vector2d& p_modulated, const Eigen::Vector2d& p_gain);
  RippleIndices Result(double divisor) const;  // divisor > 0

 private:
  double sum_ = 0.0, delta_ = 0.0;
  int samples_ = 0;
};

// A sequence of centres written once and read back in order any number of times: in
// memory up to a bound, then in an anonymous temporary file, so that a reference run of
// any length costs bounded memory.
class CentreLog {
 public:
  explicit CentreLog(std::size_t memory_entries = std::size_t{1} << 16)
      : bytes_(memory_entries * sizeof(double[2])) {}

  void Append(const Eigen::Vector2d& p) {
    const double xy[2] = {p.x(), p.y()};
    bytes_.Append(xy, sizeof xy);
  }
  std::size_t size() const { return bytes_.size() / sizeof(double[2]); }
  // Read cursor: Rewind() to the first entry; Next() returns false past the last.
  void Rewind() { bytes_.Rewind(); }
  bool Next(Eigen::Vector2d* p) {
    double xy[2];
    if (!bytes_.Read(xy, sizeof xy)) return false;
    *p = Eigen::Vector2d(xy[0], xy[1]);
    return true;
  }

 private:
  SpillBuffer bytes_;  // (x, y) pairs as raw doubles
};

}  // namespace pulsevs::control
