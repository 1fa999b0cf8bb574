#include "control/gain_tuning.h"

#include <gtest/gtest.h>

#include <cmath>

#include "control/experiment.h"
#include "control/pbvs.h"
#include "core/error.h"

namespace pulsevs::control {
namespace {

TEST(TuneGains, FollowsEquations15And16) {
  const GainTuningOptions o;  // λ = 1, e_N = 1e-3, Ts = 2 ms, M = 20
  const double e_v0 = 0.12, e_w0 = 0.6;
  const GainTuning g = TuneGains(e_v0, e_w0, o);
  const double n_real = std::log(1e-3 / e_w0) / std::log(1.0 - 0.002);
  EXPECT_NEAR(g.n_real, n_real, 1e-9);
  EXPECT_EQ(g.n_ticks, static_cast<int>(std::ceil(n_real)));
  const double w = (1.0 - std::pow(1e-3 / e_v0, 1.0 / g.n_ticks)) / 0.002;
  EXPECT_NEAR(g.weight_v, w, 1e-12);
  EXPECT_EQ(g.duty_w, 1.0);
  EXPECT_EQ(g.pulses_v, static_cast<int>(std::round(w * 20)));
  EXPECT_NEAR(g.duty_v, g.pulses_v / 20.0, 1e-15);
  // The discrete model of the weighted channel lands on e_N at tick N.
  EXPECT_NEAR(e_v0 * std::pow(1.0 - w * 0.002, g.n_ticks), 1e-3, 1e-12);
}

TEST(TuneGains, QuantisationOptions) {
  GainTuningOptions o;
  const double e_v0 = 0.12, e_w0 = 0.6;
  o.quantization = Quantization::kFloor;
  const GainTuning f = TuneGains(e_v0, e_w0, o);
  o.quantization = Quantization::kCeil;
  const GainTuning c = TuneGains(e_v0, e_w0, o);
  EXPECT_EQ(f.pulses_v, static_cast<int>(std::floor(f.weight_v * 20)));
  EXPECT_EQ(c.pulses_v, f.pulses_v + 1);
  o.resolution = 40;
  o.quantization = Quantization::kNearest;
  const GainTuning r40 = TuneGains(e_v0, e_w0, o);
  EXPECT_EQ(r40.pulses_v, static_cast<int>(std::round(r40.weight_v * 40)));
}

TEST(TuneGains, RotationModulatedWhenTranslationDominates) {
  const GainTuning g = TuneGains(0.9, 0.2, GainTuningOptions{});
  EXPECT_EQ(g.duty_v, 1.0);
  EXPECT_LT(g.duty_w, 1.0);
  EXPECT_TRUE(g.rotation_is_modulated());
}

TEST(TuneGains, EdgeCases) {
  const GainTuning z = TuneGains(0.0, 0.0, GainTuningOptions{});
  EXPECT_EQ(z.n_ticks, 0);
  EXPECT_EQ(z.duty_v, 1.0);
  const GainTuning one = TuneGains(0.3, 0.0, GainTuningOptions{});
  EXPECT_EQ(one.pulses_w, 1);  // nothing to correct: the smallest duty
  EXPECT_THROW(TuneGains(-1.0, 0.2, GainTuningOptions{}), InputError);
  EXPECT_THROW(TuneGains(NAN, 0.2, GainTuningOptions{}), InputError);
  GainTuningOptions bad;
  bad.lambda = 600.0;  // λ Ts ≥ 1
  EXPECT_THROW(TuneGains(0.1, 0.2, bad), InputError);
}

// First tick at which each error norm is at or below e_N, from a gain-tuning run.
class FirstBelow final : public TickObserver {
 public:
  explicit FirstBelow(double e) : e_(e) {}
  void OnTick(const TickRecord& r) override {
    const ErrorNorms e = ErrorNormsOf(r.X_CsC);
    if (t_v < 0 && e.translation_m <= e_) t_v = r.t;
    if (t_w < 0 && e.rotation_rad <= e_) t_w = r.t;
  }
  double t_v = -1, t_w = -1;

 private:
  double e_;
};

struct Arrival {
  double t_v, t_w, duty_v, duty_w, weight_v, weight_w;
};

Arrival ArrivalTimes(const PaperCase& c, const TimeBase& time, PoseRefresh refresh) {
  ExperimentOptions o;
  o.time = time;
  o.refresh = refresh;
  o.modes = {Modulation::kGain};
  o.max_time_s = 12.0;  // long enough for both to get there
  FirstBelow obs(o.e_final);
  ExperimentHooks hooks;
  hooks.observer = [&](Modulation) { return &obs; };
  const ExperimentResult r = RunExperiment(o, PaperInitialPose(c, o.depth_m), hooks);
  EXPECT_GT(obs.t_v, 0.0);
  EXPECT_GT(obs.t_w, 0.0);
  return {obs.t_v, obs.t_w, r.tuning.duty_v, r.tuning.duty_w, r.tuning.weight_v, r.tuning.weight_w};
}

TEST(GainTuning, BothErrorNormsReachTheThresholdWithinOneVisionPeriod) {
  // Under the assumptions of the discrete model (eq. 13: the error sampled and the command
  // refreshed every Ts) and with a fine duty resolution (Ts = 0.1 ms, M = 400: the duty is
  // the weight of eq. 16 to 1/800), both norms arrive within one vision period.
  for (const PaperCase& c : PaperTableCases()) {
    const Arrival a = ArrivalTimes(c, TimeBase{0.0001, 0.040}, PoseRefresh::kEveryTick);
    EXPECT_LE(std::abs(a.t_v - a.t_w), 0.040)
        << c.phi_xf_deg << "," << c.phi_yf_deg << "," << c.phi_z_deg << ": t_v=" << a.t_v
        << " t_w=" << a.t_w;
  }
}

TEST(GainTuning, AtThePapersResolutionTheGapIsTheQuantisationError) {
  // In the paper scenario (M = 20, command held for T̄) the duty is the weight rounded to
  // 1/20, so the tuned channel's arrival time t ≈ ln(e0/e_N)/(λ d) moves by the relative
  // rounding |d − w|/d, plus up to one vision period from the held command.
  for (const PaperCase& c : PaperTableCases()) {
    const Arrival a = ArrivalTimes(c, TimeBase{}, PoseRefresh::kHold);
    const double w = a.duty_v < 1.0 ? a.weight_v : a.weight_w;
    const double d = std::min(a.duty_v, a.duty_w);
    const double bound = std::max(a.t_v, a.t_w) * std::abs(d - w) / d + 0.040;
    EXPECT_LE(std::abs(a.t_v - a.t_w), bound)
        << c.phi_xf_deg << "," << c.phi_yf_deg << "," << c.phi_z_deg;
    EXPECT_LE(std::abs(d - w), 0.5 / 20 + 1e-12);
  }
}

TEST(GainTuning, RunLengthIsBoundedBeforeItBecomesAnInteger) {
  // λ = 1e-12 1/s makes eq. 15 ask for ~3e15 ticks: refused, naming λ (it used to wrap to a
  // negative int).
  GainTuningOptions o;
  o.lambda = 1e-12;
  std::string e;
  try {
    TuneGains(0.1, 0.5, o);
  } catch (const InputError& x) {
    e = x.what();
  }
  EXPECT_NE(e.find("more than the 1e+08 a run may have"), std::string::npos) << e;
  EXPECT_NE(e.find("lambda = 1e-12"), std::string::npos) << e;
  o.lambda = 1.0;
  EXPECT_GT(TuneGains(0.1, 0.5, o).n_ticks, 0);
}

}  // namespace
}  // namespace pulsevs::control
