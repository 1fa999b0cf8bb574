// control/band_rms.h: the online high-pass RMS against the analog Butterworth response.
#include "control/band_rms.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace pulsevs::control {
namespace {

// RMS of the filtered unit sine at f Hz over the last 20 of 40 s (after the transient): from
// a filter fed all 40 s and an identical one fed the first 20 s.
double SineRms(double f, double fc, double fs, double phase = 0.3) {
  HighPassRms all({fc, fs}), first({fc, fs});
  const int n = static_cast<int>(40.0 * fs);
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXd x(1);
    x[0] = std::sin(2.0 * M_PI * f * i / fs + phase);
    all.Add(x);
    if (i < n / 2) first.Add(x);
  }
  const double a = all.Rms(), b = first.Rms();
  return std::sqrt(std::max(0.0, (a * a * n - b * b * (n / 2)) / (n - n / 2)));
}

// |H(f)| of the 4th-order Butterworth high-pass under the bilinear transform with f_c
// prewarped: 1 / sqrt(1 + (tan(π f_c/f_s) / tan(π f/f_s))^8).
double Gain(double f, double fc, double fs) {
  const double r = std::tan(M_PI * fc / fs) / std::tan(M_PI * f / fs);
  return 1.0 / std::sqrt(1.0 + std::pow(r, 8));
}

TEST(HighPassRms, SinesFollowTheButterworthResponse) {
  const double fs = 500.0, fc = 12.5;
  for (double f : {2.0, 6.25, 12.5, 25.0, 50.0, 125.0}) {
    SCOPED_TRACE(f);
    const double expected = Gain(f, fc, fs) / std::sqrt(2.0);
    EXPECT_NEAR(SineRms(f, fc, fs), expected, 2e-3 * expected + 1e-9);
  }
  // (The loop's f = f_c: 1/√2 of the input's RMS.) A decade below, (1/10)^4.
  EXPECT_LT(SineRms(1.25, fc, fs) * std::sqrt(2.0), 1.2e-4);
}

// A constant gives exactly 0 from the first sample (steady-state start, no step transient);
// a ramp (a smooth decay, as a converging camera's velocity) almost nothing.
TEST(HighPassRms, ConstantsAndSlowSignalsGiveNoRipple) {
  HighPassRms c({12.5, 500.0});
  Eigen::Vector3d x(0.3, -2.0, 5.0);
  for (int i = 0; i < 1000; ++i) c.Add(x);
  EXPECT_EQ(c.Rms(), 0.0);
  HighPassRms d({12.5, 500.0});
  // τ = 1 s over 10 s: only the start's change of slope leaks through (|ẋ|/ω_c at most,
  // for about 1/ω_c), 2000 times less than a 50 Hz sine of the same amplitude.
  for (int i = 0; i < 5000; ++i) d.Add(x * std::exp(-i * 0.002));
  EXPECT_LT(d.Rms(), 3.5e-4 * x.norm());
  // A vector signal: the RMS of the norm, here of three equal sines at 50 Hz.
  HighPassRms v({12.5, 500.0});
  for (int i = 0; i < 20000; ++i) {
    const double s = std::sin(2.0 * M_PI * 50.0 * i / 500.0);
    v.Add(Eigen::Vector3d(s, s, s));
  }
  EXPECT_NEAR(v.Rms(), std::sqrt(3.0 / 2.0) * Gain(50.0, 12.5, 500.0), 2e-3);
}

TEST(HighPassRms, OptionsAreChecked) {
  EXPECT_EQ((HighPassRms::Options{12.5, 500.0}.Validate()), "");
  for (auto o : {HighPassRms::Options{0.0, 500.0}, HighPassRms::Options{250.0, 500.0},
                 HighPassRms::Options{-1.0, 500.0}, HighPassRms::Options{std::nan(""), 500.0}}) {
    EXPECT_NE(o.Validate(), "");
    EXPECT_THROW(HighPassRms{o}, InputError);
  }
}

}  // namespace
}  // namespace pulsevs::control
