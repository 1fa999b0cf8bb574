#pragma once
// The RMS of a signal above a cutoff frequency, measured online in O(1) memory: a 4th-order
// Butterworth high-pass run sample by sample, then the mean of the squared output.
//
//   H(z) = H₁(z) H₂(z), each an RBJ high-pass biquad with ω₀ = 2π f_c / f_s and
//   Q₁ = 1 / (2 cos(π/8)), Q₂ = 1 / (2 cos(3π/8)): the bilinear transform of the analog
//   Butterworth prototype with f_c prewarped, so |H| = 1/√2 at f_c exactly, → 1 above it and
//   falls as (f/f_c)⁴ below it.
//
// The filter starts in the steady state of its first sample (the output of a constant is
// exactly 0 from the start): a signal that starts at a non-zero value adds no step
// transient. Used for the camera's velocity above half the frame rate, 1/(2 T̄) = 12.5 Hz
// in the paper scenario, where PWM and PFM put their ripple (the pulses' fundamental is
// 1/T̄ = 25 Hz) and a carrying arm's drives may filter it.
#include <Eigen/Core>
#include <array>
#include <string>

namespace pulsevs::control {

class HighPassRms {
 public:
  struct Options {
    double cutoff_hz = 12.5;
    double sample_hz = 500.0;
    // "" if 0 < cutoff_hz < sample_hz / 2 (both finite), else the problem.
    std::string Validate() const;
  };

  // Throws InputError for invalid options.
  explicit HighPassRms(const Options& options);

  // Adds the next sample of a signal with `dims` components (1 to 6; the RMS is of the
  // Euclidean norm of the filtered vector). The number of components is fixed by the first.
  void Add(const Eigen::Ref<const Eigen::VectorXd>& x);
  double Rms() const;  // 0 before any sample
  long samples() const { return n_; }

 private:
  struct Biquad {
    double b0 = 0, b1 = 0, b2 = 0, a1 = 0, a2 = 0;
  };
  Biquad stage_[2];
  // Per component and stage, the transposed direct form II state (z1, z2).
  std::array<std::array<double, 4>, 6> z_{};
  int dims_ = 0;
  long n_ = 0;
  double sum_sq_ = 0.0;
};

}  // namespace pulsevs::control
