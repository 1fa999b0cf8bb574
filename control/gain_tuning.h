#pragma once
// Gain tuning for equal convergence time (paper eq. 13–17).
//
// Discrete model of each error norm at control tick i: e_j(i) = e_j(0) (1 − λ w_j Ts)^i.
// The larger initial norm e_max gets w = 1 and needs
//     N = ⌈log(e_N / e_max) / log(1 − λ Ts)⌉ ticks                        (eq. 15)
// to reach the threshold e_N; the other channel's weight makes it arrive at tick N too:
//     w = (1 − (e_N / e_min)^(1/N)) / (λ Ts)                               (eq. 16)
// The weight is quantised to the duty-cycle resolution Ts/T̄ (d = n/M, M = T̄/Ts) and
// becomes that channel's duty cycle; the w = 1 channel has duty 1 and is never modulated.
// Gains: λ_v = λ d_v, λ_ω = λ d_ω. Note that e_v is in metres and e_ω in radians: the
// comparison of the two is the paper's, unit-dependent by design.
#include <string>

#include "core/enum_names.h"

namespace pulsevs::control {

enum class Quantization { kNearest, kFloor, kCeil };

struct GainTuningOptions {
  double lambda = 1.0;    // λ, 1/s (also the pulse amplitude)
  double e_final = 1e-3;  // e_N, the common final threshold (m and rad)
  double ts = 0.002;      // control period, s
  int resolution = 20;    // M = T̄/Ts: duty cycles are multiples of 1/M
  Quantization quantization = Quantization::kNearest;

  std::string Validate() const;
};

struct GainTuning {
  double e_v0 = 0.0, e_w0 = 0.0;          // initial error norms (m, rad)
  double n_real = 0.0;                    // eq. 15 before rounding up
  int n_ticks = 0;                        // N
  double weight_v = 1.0, weight_w = 1.0;  // eq. 16 weights before quantisation
  int pulses_v = 0, pulses_w = 0;         // n = d·M for each channel
  double duty_v = 1.0, duty_w = 1.0;      // d = n / M
  double lambda = 1.0;
  double lambda_v() const { return lambda * duty_v; }
  double lambda_w() const { return lambda * duty_w; }
  double ratio() const { return lambda_v() / lambda_w(); }
  bool translation_is_modulated() const { return duty_v < 1.0; }
  bool rotation_is_modulated() const { return duty_w < 1.0; }
};

// The longest run the lab simulates, in control ticks (10^8: 55 h at Ts = 2 ms); run lengths
// are checked against it before they are converted to integers.
inline constexpr double kMaxRunTicks = 1e8;

// Throws InputError when the options are invalid or the norms negative / not finite, or
// when eq. 15 asks for more than kMaxRunTicks ticks (a tiny λ·Ts).
// Edge cases: if e_max ≤ e_N nothing needs to move (N = 0, both duties 1); a channel
// with e_min ≤ e_N gets the smallest duty 1/M.
GainTuning TuneGains(double e_v0, double e_w0, const GainTuningOptions& options);

constexpr auto EnumNames(Quantization) {
  return std::to_array<EnumName<Quantization>>({{Quantization::kNearest, "nearest"},
                                                {Quantization::kFloor, "floor"},
                                                {Quantization::kCeil, "ceil"}});
}

}  // namespace pulsevs::control
