// control/ripple.h: the indices, accumulated online exactly as in one pass, and the
// reference log that keeps a run of any length in bounded memory.
#include "control/ripple.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "control/experiment.h"

namespace pulsevs::control {
namespace {

std::vector<Eigen::Vector2d> RandomCentres(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 0.1);
  std::vector<Eigen::Vector2d> v(n);
  for (auto& p : v) p = Eigen::Vector2d(g(rng), g(rng));
  return v;
}

TEST(Ripple, IndicesAreTheMeanAndMaxDistance) {
  const std::vector<Eigen::Vector2d> a = {{0, 0}, {3, 4}, {1, 1}};
  const std::vector<Eigen::Vector2d> b = {{0, 0}, {0, 0}, {1, 2}, {9, 9}};  // longer: ignored
  const RippleIndices r = Ripple(a, b, 2.0);
  EXPECT_EQ(r.samples, 3);
  EXPECT_DOUBLE_EQ(r.delta, 5.0);
  EXPECT_DOUBLE_EQ(r.epsilon, (0.0 + 5.0 + 1.0) / 2.0);
}

TEST(Ripple, NonFinitePairsAreSkipped) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Eigen::Vector2d> a = {{nan, nan}, {1, 0}};
  const std::vector<Eigen::Vector2d> b = {{0, 0}, {0, 0}};
  const RippleIndices r = Ripple(a, b, 1.0);
  EXPECT_EQ(r.samples, 1);
  EXPECT_EQ(r.epsilon, 1.0);
}

TEST(RippleAccumulator, EqualsOnePassBitForBit) {
  const auto a = RandomCentres(5000, 1), b = RandomCentres(5000, 2);
  RippleAccumulator acc;
  for (std::size_t i = 0; i < a.size(); ++i) acc.Add(a[i], b[i]);
  const RippleIndices online = acc.Result(250.0), batch = Ripple(a, b, 250.0);
  EXPECT_EQ(online.epsilon, batch.epsilon);  // exact: the same sum in the same order
  EXPECT_EQ(online.delta, batch.delta);
  EXPECT_EQ(online.samples, batch.samples);
}

TEST(CentreLog, SpillsToAFileAndReadsBackExactlyAnyNumberOfTimes) {
  const auto v = RandomCentres(1000, 3);
  CentreLog log(/*memory_entries=*/64);  // most entries go to the temporary file
  for (const auto& p : v) log.Append(p);
  EXPECT_EQ(log.size(), v.size());
  for (int pass = 0; pass < 2; ++pass) {
    log.Rewind();
    Eigen::Vector2d q;
    for (std::size_t i = 0; i < v.size(); ++i) {
      ASSERT_TRUE(log.Next(&q)) << i;
      ASSERT_EQ(q, v[i]) << "pass " << pass << " entry " << i;
    }
    EXPECT_FALSE(log.Next(&q));
  }
}

TEST(Experiment, RunsKeepNoCentresWhateverTheirLength) {
  // The indices are measured online, so a run's result holds no per-tick vectors: memory
  // does not grow with max_time_s.
  ExperimentOptions o;
  o.max_time_s = 4.0;
  const ExperimentResult r = RunExperiment(o, PaperInitialPose({10, 10, 100}, o.depth_m));
  ASSERT_EQ(r.runs.size(), 3u);
  for (const ModeRun& m : r.runs) {
    EXPECT_EQ(m.result.ticks, 2000);
    EXPECT_TRUE(m.result.p_ticks.empty());
    EXPECT_TRUE(m.result.p_samples.empty());
    if (m.mode != Modulation::kGain) {
      EXPECT_GT(m.ripple_table.samples, 0);
    }
  }
}

}  // namespace
}  // namespace pulsevs::control
