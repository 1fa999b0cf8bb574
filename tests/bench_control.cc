// Speed of the controller: the whole paper table, one experiment, one control tick.
//   build/bin/bench_control --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "control/experiment.h"
#include "control/pbvs.h"
#include "control/visibility.h"

namespace pulsevs::control {
namespace {

// The 12 cases × {gain, PWM, PFM} of `pulsevs table`.
void BM_PaperTable(benchmark::State& state) {
  ExperimentOptions o;
  o.modes = {Modulation::kPwm, Modulation::kPfm};
  const std::vector<PaperCase> cases = PaperTableCases();
  for (auto _ : state) {
    double sum = 0.0;
    for (const PaperCase& c : cases) {
      const ExperimentResult r = RunExperiment(o, PaperInitialPose(c, o.depth_m));
      sum += r.runs[1].ripple_table.epsilon;
    }
    benchmark::DoNotOptimize(sum);
  }
}
BENCHMARK(BM_PaperTable)->Unit(benchmark::kMillisecond);

// One mode's run of the (10, 60, 180) case, reported per control tick.
void BM_RunPerTick(benchmark::State& state) {
  const Modulation mode = static_cast<Modulation>(state.range(0));
  const PoseRefresh refresh = static_cast<PoseRefresh>(state.range(1));
  ExperimentOptions o;
  const Pose X0 = PaperInitialPose({10, 60, 180}, o.depth_m);
  const GainTuning g = TuneGains(X0.translation().norm(), X0.ThetaU().norm(), GainTuningOptions{});
  const ChannelSchedule sv = ScheduleFor(mode, g.pulses_v, o);
  const ChannelSchedule sw = ScheduleFor(mode, g.pulses_w, o);
  ServoOptions so;
  so.max_ticks = g.n_ticks;
  so.refresh = refresh;
  std::vector<Eigen::Vector3d> pts;
  for (const auto& p : o.PointsT()) pts.push_back(o.X_CsT() * p);
  IdealPoseSource ideal;
  for (auto _ : state) {
    RunResult r = RunServo(X0, sv, sw, pts, so, &ideal);
    benchmark::DoNotOptimize(r.X_CsC_final);
  }
  // Seconds per control tick (Google Benchmark prints it with an SI prefix, e.g. 68n).
  state.counters["s_per_tick"] = benchmark::Counter(
      g.n_ticks, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_RunPerTick)
    ->ArgNames({"mode", "refresh"})
    ->Args({static_cast<int>(Modulation::kGain), static_cast<int>(PoseRefresh::kHold)})
    ->Args({static_cast<int>(Modulation::kPwm), static_cast<int>(PoseRefresh::kHold)})
    ->Args({static_cast<int>(Modulation::kPfm), static_cast<int>(PoseRefresh::kHold)})
    ->Args({static_cast<int>(Modulation::kPfm), static_cast<int>(PoseRefresh::kEveryTick)})
    ->Unit(benchmark::kMicrosecond);

void BM_SE3Exp(benchmark::State& state) {
  Eigen::Vector3d v(0.1, -0.2, 0.3), w(0.4, 0.5, -0.6);
  for (auto _ : state) {
    benchmark::DoNotOptimize(Pose::Exp(v, w, 0.002));
    v.x() += 1e-9;
  }
}
BENCHMARK(BM_SE3Exp);

void BM_ThetaU(benchmark::State& state) {
  const Pose X = PaperInitialPose({10, 60, 100}, 0.5);
  for (auto _ : state) benchmark::DoNotOptimize(X.ThetaU());
}
BENCHMARK(BM_ThetaU);

// One refresh of a visibility strategy (control/visibility.h) at the start of (10, 60, 180),
// whose decoupled path leaves the default camera's image: the switched look-ahead over the
// path, the hybrid's stacked least squares, the barrier's QP (4 features, 16 constraints).
void BM_VisibilityConstrain(benchmark::State& state) {
  VisibilityOptions o;
  o.strategy = static_cast<Visibility>(state.range(0));
  ExperimentOptions e;
  std::vector<Eigen::Vector3d> points;
  for (const Eigen::Vector3d& p : e.PointsT()) points.push_back(e.X_CsT() * p);
  VisibilityGuard guard(o, PinholeCamera::Default640x480(), points, {}, 1.0);
  // A pose near the border on the unconstrained path (0.6 s into the gain run).
  const Pose X0 = PaperInitialPose({10, 60, 180}, 0.5);
  const UnitCommand u0 = DecoupledPbvs(X0);
  const Pose X = X0 * Pose::Exp(0.6 * u0.v_hat, 0.6 * u0.w_hat, 1.0);
  const UnitCommand u = DecoupledPbvs(X);
  int active = 0;
  for (auto _ : state) {
    const VisibilityGuard::Outcome out = guard.Constrain(X, u, 0.6, 1.0);
    active += out.active;
    benchmark::DoNotOptimize(out);
  }
  state.counters["active"] = static_cast<double>(active) / state.iterations();
}
BENCHMARK(BM_VisibilityConstrain)
    ->Arg(static_cast<int>(Visibility::kSwitched))
    ->Arg(static_cast<int>(Visibility::kHybrid))
    ->Arg(static_cast<int>(Visibility::kBarrier))
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace pulsevs::control

BENCHMARK_MAIN();
