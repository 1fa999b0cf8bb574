#include "control/schedule.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"

namespace pulsevs::control {
namespace {

constexpr double kTs = 0.002;
constexpr int kM = 20;

double OnTime(const ChannelSchedule& s) {
  double sum = 0.0;
  for (const Interval& iv : s.on_intervals()) {
    EXPECT_LE(iv.begin, iv.end);
    EXPECT_GE(iv.begin, 0.0);
    EXPECT_LE(iv.end, kM * kTs + 1e-15);
    sum += iv.end - iv.begin;
  }
  for (std::size_t i = 1; i < s.on_intervals().size(); ++i) {
    EXPECT_LE(s.on_intervals()[i - 1].end, s.on_intervals()[i].begin + 1e-15);  // disjoint
  }
  return sum;
}

// Mean of GainAt over a fine uniform grid: an independent check of the intervals.
double SampledMean(const ChannelSchedule& s) {
  const int n = 400000;
  double sum = 0.0;
  for (int i = 0; i < n; ++i) sum += s.GainAt((i + 0.5) * s.period() / n);
  return sum / n;
}

TEST(ChannelSchedule, EveryModeAveragesToExactlyTheDuty) {
  const double lambda = 1.3;
  for (Modulation m :
       {Modulation::kGain, Modulation::kPwm, Modulation::kPfm, Modulation::kPfmGrid}) {
    for (int n = 1; n <= kM; ++n) {
      const ChannelSchedule s(m, lambda, n, kM, kTs);
      const double d = static_cast<double>(n) / kM;
      EXPECT_NEAR(s.MeanGain(), lambda * d, 1e-14) << NameOf(m) << " n=" << n;
      if (m != Modulation::kGain && n < kM) {
        EXPECT_EQ(s.on_gain(), lambda);
        EXPECT_NEAR(OnTime(s), n * kTs, 1e-15) << NameOf(m) << " n=" << n;
      }
      EXPECT_NEAR(SampledMean(s), lambda * d, 2e-5) << NameOf(m) << " n=" << n;
    }
  }
}

TEST(ChannelSchedule, PwmIsOnePulseAtThePeriodStart) {
  const ChannelSchedule s(Modulation::kPwm, 1.0, 15, kM, kTs);
  ASSERT_EQ(s.on_intervals().size(), 1u);
  EXPECT_EQ(s.on_intervals()[0].begin, 0.0);
  EXPECT_NEAR(s.on_intervals()[0].end, 15 * kTs, 1e-16);
  EXPECT_EQ(s.GainAt(0.0), 1.0);
  EXPECT_EQ(s.GainAt(0.0299), 1.0);
  EXPECT_EQ(s.GainAt(0.0301), 0.0);
}

TEST(ChannelSchedule, PfmPulsesStartOffTheGrid) {
  const int n = 15;
  const ChannelSchedule s(Modulation::kPfm, 1.0, n, kM, kTs);
  ASSERT_EQ(s.on_intervals().size(), static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    EXPECT_NEAR(s.on_intervals()[k].begin, k * 0.040 / n, 1e-16);
    EXPECT_NEAR(s.on_intervals()[k].end - s.on_intervals()[k].begin, kTs, 1e-16);
  }
  // T̄/n = 2.667 ms: pulse 1 starts at 2.667 ms, inside the second tick.
  EXPECT_EQ(s.GainAt(0.0025), 0.0);
  EXPECT_EQ(s.GainAt(0.0027), 1.0);
}

TEST(ChannelSchedule, GridPfmUsesWholeTickSlots) {
  const int n = 15;
  const ChannelSchedule s(Modulation::kPfmGrid, 1.0, n, kM, kTs);
  for (int k = 0; k < n; ++k) {
    const double b = s.on_intervals()[k].begin / kTs;
    EXPECT_NEAR(b, std::floor(k * kM / static_cast<double>(n)), 1e-12);
  }
}

TEST(ChannelSchedule, FullDutyIsNeverModulated) {
  for (Modulation m : {Modulation::kPwm, Modulation::kPfm, Modulation::kGain}) {
    const ChannelSchedule s(m, 2.0, kM, kM, kTs);
    ASSERT_EQ(s.on_intervals().size(), 1u);
    EXPECT_EQ(s.GainAt(0.0391), 2.0);
  }
}

TEST(ChannelSchedule, RejectsBadArguments) {
  EXPECT_THROW(ChannelSchedule(Modulation::kPwm, 1.0, 0, kM, kTs), InputError);
  EXPECT_THROW(ChannelSchedule(Modulation::kPwm, 1.0, 21, kM, kTs), InputError);
  EXPECT_THROW(ChannelSchedule(Modulation::kPwm, -1.0, 5, kM, kTs), InputError);
  EXPECT_THROW(ChannelSchedule(Modulation::kPwm, 1.0, 5, kM, 0.0), InputError);
}

}  // namespace
}  // namespace pulsevs::control
