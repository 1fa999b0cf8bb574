#include "control/experiment.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "control/pbvs.h"
#include "core/error.h"

namespace pulsevs::control {

namespace {
bool DutyOk(double d, int M) {
  if (d == 0.0) return true;
  return std::isfinite(d) && d > 0.0 && d <= 1.0 + 1e-12 &&
         std::abs(d * M - std::round(d * M)) < 1e-9 * M;
}
}  // namespace

std::string ExperimentOptions::Validate() const {
  std::string p = time.Validate();
  if (!p.empty()) return p;
  std::ostringstream os;
  os.precision(17);
  GainTuningOptions g{lambda, e_final, time.ts, time.TicksPerPeriod(), quantization};
  p = g.Validate();
  if (!p.empty()) return p;
  if (points_T.empty() && !(std::isfinite(target_side_m) && target_side_m > 0.0)) {
    os << "target side must be finite and positive, got " << target_side_m;
  } else if (!(std::isfinite(depth_m) && depth_m > 0.0)) {
    os << "depth must be finite and positive, got " << depth_m;
  } else if (latency_frames < 0 || latency_frames > 1000) {
    os << "latency_frames must be in [0, 1000], got " << latency_frames;
  } else if (!std::isfinite(max_time_s) || max_time_s < 0.0 || max_time_s > 1e5) {
    os << "max_time_s must be in [0, 1e5] (0: the paper's N ticks), got " << max_time_s;
  } else if (!DutyOk(duty_v, time.TicksPerPeriod()) ||
             !DutyOk(duty_w, time.TicksPerPeriod())) {
    os << "duty cycles must be 0 (tuned) or multiples of ts/tbar = 1/" << time.TicksPerPeriod()
       << " in (0, 1], got duty_v=" << duty_v << " duty_w=" << duty_w;
  } else if (!std::isfinite(converge_threshold) || converge_threshold < 0.0) {
    os << "converge_threshold must be 0 (2 e_final) or positive, got " << converge_threshold;
  } else if (modes.empty()) {
    os << "at least one mode is needed";
  }
  return os.str();
}

std::vector<Eigen::Vector3d> ExperimentOptions::PointsT() const {
  if (!points_T.empty()) return points_T;
  const double h = 0.5 * target_side_m;
  return {{-h, -h, 0.0}, {h, -h, 0.0}, {h, h, 0.0}, {-h, h, 0.0}};
}

Pose ExperimentOptions::X_CsT() const {
  return Pose(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, depth_m));
}

Pose PaperInitialPose(const PaperCase& c, double depth_m) {
  const double d2r = M_PI / 180.0;
  const Eigen::Matrix3d R =
      RotationFromThetaU(Eigen::Vector3d(c.phi_xf_deg * d2r, c.phi_yf_deg * d2r, 0.0)) *
      RotationFromThetaU(Eigen::Vector3d(0.0, 0.0, c.phi_z_deg * d2r));
  const Eigen::Vector3d centre(0.0, 0.0, depth_m);
  return Pose(R, centre - R * centre);
}

std::vector<PaperCase> PaperTableCases() {
  std::vector<PaperCase> out;
  const double planes[4][2] = {{10, 10}, {60, 10}, {10, 60}, {60, 60}};
  for (const auto& pl : planes) {
    for (double z : {30.0, 100.0, 180.0}) out.push_back({pl[0], pl[1], z});
  }
  return out;
}

const ModeRun* ExperimentResult::Find(Modulation m) const {
  for (const ModeRun& r : runs) {
    if (r.mode == m) return &r;
  }
  return nullptr;
}

ChannelSchedule ScheduleFor(Modulation mode, int pulses, const ExperimentOptions& o) {
  return ChannelSchedule(mode, o.lambda, pulses, o.time.TicksPerPeriod(), o.time.ts);
}

namespace {

// Eq. 13–17 from the initial error, then the hand-set duty cycles if any.
GainTuning TuneForExperiment(const ExperimentOptions& o, const Pose& X_CsC0) {
  const int M = o.time.TicksPerPeriod();
  const ErrorNorms e0 = ErrorNormsOf(X_CsC0);
  GainTuning g = TuneGains(e0.translation_m, e0.rotation_rad,
                           GainTuningOptions{o.lambda, o.e_final, o.time.ts, M, o.quantization});
  if (o.duty_v > 0.0) {
    g.pulses_v = static_cast<int>(std::lround(o.duty_v * M));
    g.duty_v = static_cast<double>(g.pulses_v) / M;
  }
  if (o.duty_w > 0.0) {
    g.pulses_w = static_cast<int>(std::lround(o.duty_w * M));
    g.duty_w = static_cast<double>(g.pulses_w) / M;
  }
  return g;
}

// PFM is sampled once per pulse period of its modulated channel: k·T̄/n, k = 1…n.
std::vector<double> PfmSampleOffsets(const GainTuning& g, const ExperimentOptions& o) {
  const int n = g.translation_is_modulated() ? g.pulses_v
                : g.rotation_is_modulated()  ? g.pulses_w
                                             : o.time.TicksPerPeriod();
  std::vector<double> offsets;
  for (int k = 1; k <= n; ++k) offsets.push_back(k == n ? o.time.tbar : k * o.time.tbar / n);
  return offsets;
}

// Runs one mode of the experiment; with_hooks = false gives the ideal, noise-free pose.
class ModeRunner {
 public:
  ModeRunner(const ExperimentOptions& o, const Pose& X_CsC0, const ExperimentHooks& hooks,
             const ExperimentResult& out)
      : o_(o), X_CsC0_(X_CsC0), hooks_(hooks), g_(out.tuning), run_ticks_(out.run_ticks),
        pfm_offsets_(PfmSampleOffsets(out.tuning, o)) {
    const Pose X_CsT = o.X_CsT();
    for (const Eigen::Vector3d& p : o.PointsT()) points_Cs_.push_back(X_CsT * p);
    any_pfm_ = std::any_of(o.modes.begin(), o.modes.end(), [](Modulation m) {
      return m == Modulation::kPfm || m == Modulation::kPfmGrid;
    });
  }

  ModeRun Run(Modulation mode, bool with_hooks) {
    ServoOptions so;
    so.time = o_.time;
    so.refresh = o_.refresh;
    so.lost = o_.lost;
    so.latency_frames = o_.latency_frames;
    so.max_ticks = run_ticks_;
    so.converge_threshold = o_.ConvergeThreshold();
    so.stop_on_converge = o_.stop_on_converge && o_.max_time_s > 0.0;
    so.record_estimates = with_hooks && hooks_.source;
    if (mode != Modulation::kPwm && (mode != Modulation::kGain || any_pfm_)) {
      so.sample_offsets = pfm_offsets_;
    }
    ModeRun mr;
    mr.mode = mode;
    mr.duty_v = g_.duty_v;
    mr.duty_w = g_.duty_w;
    PoseSource* src = with_hooks && hooks_.source ? hooks_.source(mode) : nullptr;
    TickObserver* obs = with_hooks && hooks_.observer ? hooks_.observer(mode) : nullptr;
    Plant* plant = hooks_.plant ? hooks_.plant(mode) : nullptr;
    mr.result = RunServo(X_CsC0_, ScheduleFor(mode, g_.pulses_v, o_),
                         ScheduleFor(mode, g_.pulses_w, o_), points_Cs_, so,
                         src ? src : &ideal_, obs, plant);
    return mr;
  }

 private:
  const ExperimentOptions& o_;
  const Pose& X_CsC0_;
  const ExperimentHooks& hooks_;
  const GainTuning& g_;
  int run_ticks_;
  std::vector<double> pfm_offsets_;
  std::vector<Eigen::Vector3d> points_Cs_;
  bool any_pfm_ = false;
  IdealPoseSource ideal_;
};

// The ripple indices of mr against the gain-tuning run `gain` (same source) and, with a
// source, against the ideal noise-free gain run: literal (every tick, ε = Σd/N) and table
// convention (PWM every tick, PFM per pulse period, ε = Σd/⌊N/M⌋).
void AddRipple(const ModeRun& gain, const ModeRun* ideal_gain, int periods, ModeRun* mr) {
  auto literal = [&](const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b,
                     int ticks) { return Ripple(a, b, std::max(1, ticks)); };
  const bool per_tick = mr->mode == Modulation::kPwm || mr->mode == Modulation::kGain;
  const RunResult& a = mr->result;
  const RunResult& b = gain.result;
  const int n = std::min(a.ticks, b.ticks);
  if (mr->mode != Modulation::kGain) {
    mr->ripple_literal = literal(a.p_ticks, b.p_ticks, n);
    mr->ripple_table = per_tick ? Ripple(a.p_ticks, b.p_ticks, periods)
                                : Ripple(a.p_samples, b.p_samples, periods);
    if (ideal_gain) {
      mr->ripple_literal_estimated = literal(a.p_ticks_estimated, b.p_ticks_estimated, n);
      mr->ripple_table_estimated =
          per_tick ? Ripple(a.p_ticks_estimated, b.p_ticks_estimated, periods)
                   : Ripple(a.p_samples_estimated, b.p_samples_estimated, periods);
    }
  }
  if (ideal_gain) {
    const RunResult& c = ideal_gain->result;
    mr->ripple_literal_vs_ideal = literal(a.p_ticks, c.p_ticks, std::min(a.ticks, c.ticks));
    mr->ripple_table_vs_ideal = per_tick ? Ripple(a.p_ticks, c.p_ticks, periods)
                                         : Ripple(a.p_samples, c.p_samples, periods);
  }
}

}  // namespace

ExperimentResult RunExperiment(const ExperimentOptions& o, const Pose& X_CsC0,
                               const ExperimentHooks& hooks) {
  const std::string problem = o.Validate();
  if (!problem.empty()) throw InputError("experiment: " + problem);
  ExperimentResult out;
  out.tuning = TuneForExperiment(o, X_CsC0);
  out.run_ticks = o.max_time_s > 0.0 ? static_cast<int>(std::llround(o.max_time_s / o.time.ts))
                                     : out.tuning.n_ticks;
  const bool with_source = static_cast<bool>(hooks.source);
  out.has_estimates = with_source;
  ModeRunner runner(o, X_CsC0, hooks, out);
  const ModeRun gain = runner.Run(Modulation::kGain, true);
  ModeRun ideal_gain;
  if (with_source) ideal_gain = runner.Run(Modulation::kGain, false);
  const int periods = std::max(1, out.run_ticks / o.time.TicksPerPeriod());
  for (Modulation mode : o.modes) {
    ModeRun mr = mode == Modulation::kGain ? gain : runner.Run(mode, true);
    AddRipple(gain, with_source ? &ideal_gain : nullptr, periods, &mr);
    out.runs.push_back(std::move(mr));
  }
  return out;
}

}  // namespace pulsevs::control
