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
  } else if (max_time_s / time.ts > kMaxRunTicks) {
    os.precision(6);
    os << "max_time_s / ts = " << max_time_s / time.ts << " ticks, more than the " << kMaxRunTicks
       << " a run may have (max_time_s " << max_time_s << " s, ts " << time.ts << " s)";
  } else if (!DutyOk(duty_v, time.TicksPerPeriod()) || !DutyOk(duty_w, time.TicksPerPeriod())) {
    os << "duty cycles must be 0 (tuned) or multiples of ts/tbar = 1/" << time.TicksPerPeriod()
       << " in (0, 1], got duty_v=" << duty_v << " duty_w=" << duty_w;
  } else if (!std::isfinite(converge_threshold) || converge_threshold < 0.0) {
    os << "converge_threshold must be 0 (2 e_final) or positive, got " << converge_threshold;
  } else if (modes.empty()) {
    os << "at least one mode is needed";
  } else if (!feature_radii_m.empty() && feature_radii_m.size() != PointsT().size()) {
    os << "feature_radii_m: " << feature_radii_m.size() << " radii for " << PointsT().size()
       << " points";
  } else if (!visibility.Validate().empty()) {
    os << visibility.Validate();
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

std::vector<Pose> ExperimentOptions::GoalTwins() const {
  const Pose X_CsT = this->X_CsT();
  std::vector<Pose> out;
  for (const Pose& S : plate_symmetries) out.push_back(X_CsT * S * X_CsT.inverse());
  return out;
}

std::string PaperCaseProblem(const PaperCase& c) {
  for (double a : {c.phi_xf_deg, c.phi_yf_deg, c.phi_z_deg}) {
    if (!(std::abs(a) <= 360.0)) {
      std::ostringstream os;
      os.precision(15);  // the digits a user types
      os << "[" << c.phi_xf_deg << ", " << c.phi_yf_deg << ", " << c.phi_z_deg
         << "] deg: expected angles in [-360, 360] deg";
      return os.str();
    }
  }
  return "";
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

// The centres of a reference run (the gain-tuning run, or the ideal noise-free gain run)
// that the other runs are measured against, as they arrive.
struct ReferenceCentres {
  CentreLog ticks, samples, ticks_estimated, samples_estimated;
};

// Measures a run against the references while it runs (and optionally records it as a
// reference itself): the pairs of Ripple() over min(sizes), accumulated in time order.
class RippleMeter final : public CentreSink {
 public:
  // gain / ideal: the references (null: not measured); estimates: also the estimated
  // centres against gain's; record: where this run's own centres go (null: nowhere).
  RippleMeter(ReferenceCentres* gain, ReferenceCentres* ideal, bool estimates,
              ReferenceCentres* record)
      : gain_(gain), ideal_(ideal), estimates_(estimates), record_(record) {
    for (ReferenceCentres* r : {gain_, ideal_}) {
      if (r == nullptr) continue;
      for (CentreLog* l : {&r->ticks, &r->samples, &r->ticks_estimated, &r->samples_estimated}) {
        l->Rewind();
      }
    }
  }

  void OnTickCentre(const Eigen::Vector2d& p, const Eigen::Vector2d& p_est) override {
    Take(p, p_est, &ReferenceCentres::ticks, &ReferenceCentres::ticks_estimated, &tick_);
  }
  void OnSampleCentre(const Eigen::Vector2d& p, const Eigen::Vector2d& p_est) override {
    Take(p, p_est, &ReferenceCentres::samples, &ReferenceCentres::samples_estimated, &sample_);
  }

  // Accumulators per instant kind: [0] vs gain, [1] estimated vs gain, [2] vs ideal.
  struct Set {
    RippleAccumulator vs_gain, estimated_vs_gain, vs_ideal;
  };
  const Set& ticks() const { return tick_; }
  const Set& samples() const { return sample_; }

 private:
  using Log = CentreLog ReferenceCentres::*;
  void Take(const Eigen::Vector2d& p, const Eigen::Vector2d& p_est, Log log, Log log_est,
            Set* set) {
    Eigen::Vector2d q;
    if (gain_ != nullptr && (gain_->*log).Next(&q)) set->vs_gain.Add(p, q);
    if (gain_ != nullptr && estimates_ && (gain_->*log_est).Next(&q)) {
      set->estimated_vs_gain.Add(p_est, q);
    }
    if (ideal_ != nullptr && (ideal_->*log).Next(&q)) set->vs_ideal.Add(p, q);
    if (record_ != nullptr) {
      (record_->*log).Append(p);
      if (estimates_) (record_->*log_est).Append(p_est);
    }
  }

  ReferenceCentres* gain_;
  ReferenceCentres* ideal_;
  bool estimates_;
  ReferenceCentres* record_;
  Set tick_, sample_;
};

// Runs one mode of the experiment; with_hooks = false gives the ideal, noise-free pose.
class ModeRunner {
 public:
  ModeRunner(const ExperimentOptions& o, const Pose& X_CsC0, const ExperimentHooks& hooks,
             const ExperimentResult& out)
      : o_(o),
        X_CsC0_(X_CsC0),
        hooks_(hooks),
        g_(out.tuning),
        run_ticks_(out.run_ticks),
        pfm_offsets_(PfmSampleOffsets(out.tuning, o)) {
    const Pose X_CsT = o.X_CsT();
    for (const Eigen::Vector3d& p : o.PointsT()) points_Cs_.push_back(X_CsT * p);
    any_pfm_ = std::any_of(o.modes.begin(), o.modes.end(), [](Modulation m) {
      return m == Modulation::kPfm || m == Modulation::kPfmGrid;
    });
  }

  ModeRun Run(Modulation mode, bool with_hooks, CentreSink* centres) {
    ServoOptions so;
    so.time = o_.time;
    so.refresh = o_.refresh;
    so.lost = o_.lost;
    so.latency_frames = o_.latency_frames;
    so.max_ticks = run_ticks_;
    so.converge_threshold = o_.ConvergeThreshold();
    so.stop_on_converge = o_.stop_on_converge && o_.max_time_s > 0.0;
    so.record_estimates = with_hooks && hooks_.source;
    so.keep_centres = false;  // measured online: memory independent of the run's length
    so.pulse_phase_seed = o_.pulse_phase_seed;
    so.goal_twins = o_.GoalTwins();
    so.visibility = o_.visibility;
    so.camera = o_.camera;
    so.feature_radii_m = o_.feature_radii_m;
    // (Not when T̄ = Ts: half the frame rate is then the Nyquist frequency, nothing above.)
    if (o_.measure_camera_band && o_.time.tbar > o_.time.ts) {
      so.camera_band_hz = 0.5 / o_.time.tbar;
      so.camera_band_skip_ticks = kCameraBandSkipPeriods * o_.time.TicksPerPeriod();
    }
    if (mode != Modulation::kPwm && (mode != Modulation::kGain || any_pfm_)) {
      so.sample_offsets = pfm_offsets_;
    }
    ModeRun mr;
    mr.mode = mode;
    mr.duty_v = g_.duty_v;
    mr.duty_w = g_.duty_w;
    mr.goal_twins = so.goal_twins;
    for (const Pose& G : so.goal_twins) mr.initial_twins.push_back(G * X_CsC0_);
    PoseSource* src = with_hooks && hooks_.source ? hooks_.source(mode) : nullptr;
    TickObserver* obs = with_hooks && hooks_.observer ? hooks_.observer(mode) : nullptr;
    Plant* plant = hooks_.plant ? hooks_.plant(mode) : nullptr;
    mr.result =
        RunServo(X_CsC0_, ScheduleFor(mode, g_.pulses_v, o_), ScheduleFor(mode, g_.pulses_w, o_),
                 points_Cs_, so, src ? src : &ideal_, obs, plant, centres);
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

// The indices of one run from its meter: literal (every tick, ε = Σd/N over the ticks both
// runs made) and table convention (PWM and gain every tick, PFM per pulse period,
// ε = Σd/⌊N/M⌋).
RippleIndices Literal(const RippleAccumulator& a, int ticks_a, int ticks_b) {
  return a.Result(std::max(1, std::min(ticks_a, ticks_b)));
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
  const double periods = std::max(1, out.run_ticks / o.time.TicksPerPeriod());
  ModeRunner runner(o, X_CsC0, hooks, out);

  ReferenceCentres gain_ref, ideal_ref;
  int ideal_ticks = 0;
  RippleMeter gain_meter(nullptr, nullptr, with_source, &gain_ref);
  ModeRun gain = runner.Run(Modulation::kGain, true, &gain_meter);
  if (with_source) {  // the noise-free reference, measured against the gain run as it goes
    RippleMeter ideal_meter(&gain_ref, nullptr, false, &ideal_ref);
    const ModeRun ideal_gain = runner.Run(Modulation::kGain, false, &ideal_meter);
    ideal_ticks = ideal_gain.result.ticks;
    gain.ripple_literal_vs_ideal =
        Literal(ideal_meter.ticks().vs_gain, gain.result.ticks, ideal_gain.result.ticks);
    gain.ripple_table_vs_ideal = ideal_meter.ticks().vs_gain.Result(periods);
  }
  for (Modulation mode : o.modes) {
    if (mode == Modulation::kGain) {
      out.runs.push_back(gain);
      continue;
    }
    RippleMeter meter(&gain_ref, with_source ? &ideal_ref : nullptr, with_source, nullptr);
    ModeRun mr = runner.Run(mode, true, &meter);
    const bool per_tick = mode == Modulation::kPwm;
    const RippleMeter::Set& table = per_tick ? meter.ticks() : meter.samples();
    const int a = mr.result.ticks, b = gain.result.ticks;
    mr.ripple_literal = Literal(meter.ticks().vs_gain, a, b);
    mr.ripple_table = table.vs_gain.Result(periods);
    if (with_source) {
      mr.ripple_literal_estimated = Literal(meter.ticks().estimated_vs_gain, a, b);
      mr.ripple_table_estimated = table.estimated_vs_gain.Result(periods);
      mr.ripple_literal_vs_ideal = Literal(meter.ticks().vs_ideal, a, ideal_ticks);
      mr.ripple_table_vs_ideal = table.vs_ideal.Result(periods);
    }
    out.runs.push_back(std::move(mr));
  }
  return out;
}

}  // namespace pulsevs::control
