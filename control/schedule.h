#pragma once
// Gain schedules of one channel over a vision period [0, T̄) (paper Section III.B, IV).
//
// A channel with duty d = n/M (M = T̄/Ts) has a mean gain λ d over each period:
//  - kGain (gain tuning, the "non-rippled continuous case"): constant λ d;
//  - kPwm: one pulse of amplitude λ and width n·Ts at the start of the period;
//  - kPfm: n pulses of amplitude λ and width Ts, pulse k starting at k·T̄/n, k = 0…n−1.
//    These instants are generally off the Ts grid and are integrated exactly;
//  - kPfmGrid: as kPfm but pulse k occupies tick slot ⌊k·M/n⌋ (grid-aligned variant).
// A channel with d = 1 is on at λ all the time, whatever the mode.
#include <string>
#include <vector>

#include "core/enum_names.h"

namespace pulsevs::control {

enum class Modulation { kGain, kPwm, kPfm, kPfmGrid };

constexpr auto EnumNames(Modulation) {
  return std::to_array<EnumName<Modulation>>({{Modulation::kGain, "gain"},
                                              {Modulation::kPwm, "pwm"},
                                              {Modulation::kPfm, "pfm"},
                                              {Modulation::kPfmGrid, "pfm-grid"}});
}
// The one parser of mode lists (a scenario's `modes`, a study's `grid.modes`, `--modes`,
// `--mode`): the names in order. An unknown name, an empty name (a stray comma), a mode
// given twice or no mode at all is refused. Returns "" and sets *out, or a one-line message
// naming the item (the caller adds the file and key or the option).
std::string ParseModes(const std::vector<std::string>& names, std::vector<Modulation>* out);
// "" or what is wrong with a list of modes already parsed (a mode twice, or none): the
// rule of the scenario's `modes` setting.
std::string ModesProblem(const std::vector<Modulation>& modes);

struct Interval {
  double begin = 0.0, end = 0.0;  // seconds from the start of the period
};

class ChannelSchedule {
 public:
  // amplitude λ (> 0), pulses n ∈ [1, M], ts > 0, M ≥ 1 (T̄ = M·Ts).
  ChannelSchedule(Modulation mode, double amplitude, int pulses, int ticks_per_period, double ts);

  Modulation mode() const { return mode_; }
  double duty() const { return static_cast<double>(n_) / m_; }
  int pulses() const { return n_; }
  double period() const { return m_ * ts_; }
  // The gain while "on": λ for pulsed modes, λ d for kGain (or when d = 1: λ).
  double on_gain() const { return on_gain_; }
  // Sorted, disjoint on-intervals within [0, T̄]; outside them the gain is 0.
  const std::vector<Interval>& on_intervals() const { return on_; }
  // Gain at time t within the period (t in [0, T̄)), right-continuous.
  double GainAt(double t) const;
  // Exact mean of the gain over one period (= λ d by construction).
  double MeanGain() const;

 private:
  Modulation mode_;
  int n_, m_;
  double ts_, on_gain_;
  std::vector<Interval> on_;
};

}  // namespace pulsevs::control
