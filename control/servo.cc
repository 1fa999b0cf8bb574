#include "control/servo.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <optional>
#include <random>
#include <sstream>

#include "control/band_rms.h"
#include "control/pbvs.h"
#include "control/plant.h"
#include "control/visibility.h"
#include "core/error.h"

namespace pulsevs::control {

std::string ServoOptions::Validate() const {
  std::string p = time.Validate();
  if (!p.empty()) return p;
  std::ostringstream os;
  os.precision(17);
  if (camera_band_skip_ticks < 0) {
    os << "camera_band_skip_ticks must be >= 0, got " << camera_band_skip_ticks;
  } else if (latency_frames < 0) {
    os << "latency_frames must be >= 0, got " << latency_frames;
  } else if (max_ticks < 0) {
    os << "max_ticks must be >= 0, got " << max_ticks;
  } else if (!(std::isfinite(converge_threshold) && converge_threshold > 0.0)) {
    os << "converge_threshold must be finite and positive, got " << converge_threshold;
  } else if (!(std::isfinite(diverge_translation_m) && diverge_translation_m > 0.0)) {
    os << "diverge_translation_m must be finite and positive, got " << diverge_translation_m;
  } else if (!visibility.Validate().empty()) {
    os << visibility.Validate();
  } else if (visibility.strategy != Visibility::kNone && !camera) {
    os << "visibility strategy " << NameOf(visibility.strategy)
       << " needs the camera whose image bounds the features";
  } else if (const auto bad =
                 std::find_if(feature_radii_m.begin(), feature_radii_m.end(),
                              [](double r) { return !(std::isfinite(r) && r >= 0.0); });
             bad != feature_radii_m.end()) {
    os << "feature radius " << (bad - feature_radii_m.begin()) << " must be finite and >= 0, got "
       << *bad;
  } else if (camera && !camera->Validate().empty()) {
    os << "visibility camera: " << camera->Validate();
  } else if (visibility.strategy != Visibility::kNone &&
             !visibility.ValidateFor(*camera, time.tbar).empty()) {
    os << visibility.ValidateFor(*camera, time.tbar);
  } else if (camera_band_hz != 0.0 && !HighPassRms::Options{camera_band_hz}.Validate().empty()) {
    os << "camera_band_hz must be 0 (off) or finite and positive, got " << camera_band_hz;
  } else {
    for (double s : sample_offsets) {
      if (!(std::isfinite(s) && s > 0.0 && s <= time.tbar * (1.0 + 1e-12))) {
        os << "sample offsets must lie in (0, tbar], got " << s;
        break;
      }
    }
  }
  return os.str();
}

Eigen::Vector2d FeatureCentre(const Pose& X_CsC, const std::vector<Eigen::Vector3d>& points_Cs) {
  const Eigen::Matrix3d& R = X_CsC.rotation();
  const Eigen::Vector3d& t = X_CsC.translation();
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (const Eigen::Vector3d& P : points_Cs) {
    const Eigen::Vector3d p_C = R.transpose() * (P - t);
    sum += Eigen::Vector2d(p_C.x() / p_C.z(), p_C.y() / p_C.z());
  }
  return sum / static_cast<double>(points_Cs.size());
}

namespace {

// One piece of a period, [begin, begin + dur), with constant gains.
struct Segment {
  double dur = 0.0;
  double gain_v = 0.0, gain_w = 0.0;
  bool starts_tick = false;  // begins on a tick boundary
  bool ends_tick = false;    // ends on a tick boundary
  bool ends_sample = false;  // a sample instant at its end
  double end = 0.0;          // offset of its end within the period
  int cls = 0;               // index into the distinct (gains, duration) classes
};

struct SegmentClass {
  double dur, gain_v, gain_w;
};

// The breakpoints and pieces of one vision period: identical for every period.
struct PeriodPlan {
  std::vector<Segment> segments;
  std::vector<SegmentClass> classes;
};

// The tick grid of a period and the shift of its schedule by phi = shift · ts.
struct PlanGrid {
  double ts, tbar, tol, phi;
  int M;  // ticks per period
  // An instant of the schedule moved by phi, within [0, tbar] (the period's end stays its end).
  double Moved(double x) const { return x + phi > tbar + tol ? x + phi - tbar : x + phi; }
  bool OnGrid(double x) const {
    const double m = std::round(x / ts);
    return std::abs(x - m * ts) <= tol;
  }
  double SnapToGrid(double x) const {
    const long m = std::lround(x / ts);
    return m == M ? tbar : m * ts;
  }
};

// The period's breakpoints, sorted: ticks, the moved pulse edges and sample instants, those
// closer than tol merged (preferring tick-grid values: listed first and equal within tol,
// the first of each run is kept), those on the grid snapped to it.
std::vector<double> Breakpoints(const ChannelSchedule& sv, const ChannelSchedule& sw,
                                const std::vector<double>& samples, const PlanGrid& g) {
  std::vector<double> b;
  for (int m = 0; m <= g.M; ++m) b.push_back(m == g.M ? g.tbar : m * g.ts);
  for (const ChannelSchedule* s : {&sv, &sw}) {
    for (const Interval& iv : s->on_intervals()) {
      b.push_back(g.Moved(iv.begin));
      b.push_back(g.Moved(iv.end));
    }
  }
  for (double s : samples) b.push_back(s);
  std::sort(b.begin(), b.end());
  std::vector<double> u;
  for (double x : b) {
    if (x < -g.tol || x > g.tbar + g.tol) continue;
    if (u.empty() || x - u.back() > g.tol) u.push_back(x);
  }
  for (double& x : u) {
    if (g.OnGrid(x)) x = g.SnapToGrid(x);
  }
  return u;
}

// The class of s in plan->classes, added if new. Classes: equal gains and durations (to
// 1e-15 s) share one exponential per period.
int SegmentClassOf(const Segment& s, PeriodPlan* plan) {
  for (std::size_t c = 0; c < plan->classes.size(); ++c) {
    const SegmentClass& sc = plan->classes[c];
    if (sc.gain_v == s.gain_v && sc.gain_w == s.gain_w && std::abs(sc.dur - s.dur) < 1e-15) {
      return static_cast<int>(c);
    }
  }
  plan->classes.push_back({s.dur, s.gain_v, s.gain_w});
  return static_cast<int>(plan->classes.size()) - 1;
}

// The plan with every pulse and sample instant `shift` ticks later in the period (wrapping
// round its end; 0: as scheduled, phase-locked to the frame).
PeriodPlan MakePlan(const ChannelSchedule& sv, const ChannelSchedule& sw, const ServoOptions& o,
                    int shift = 0) {
  const double tbar = o.time.tbar;
  const PlanGrid g{o.time.ts, tbar, 1e-12 * tbar, shift * o.time.ts, o.time.TicksPerPeriod()};
  std::vector<double> samples;
  for (double s : o.sample_offsets) samples.push_back(g.Moved(std::min(s, tbar)));
  const std::vector<double> u = Breakpoints(sv, sw, samples, g);
  PeriodPlan plan;
  for (std::size_t k = 0; k + 1 < u.size(); ++k) {
    Segment s;
    s.dur = u[k + 1] - u[k];
    const double mid = 0.5 * (u[k] + u[k + 1]);
    const double at = mid - g.phi < 0.0 ? mid - g.phi + tbar : mid - g.phi;  // in the schedule
    s.gain_v = sv.GainAt(at);
    s.gain_w = sw.GainAt(at);
    s.starts_tick = g.OnGrid(u[k]);
    s.ends_tick = g.OnGrid(u[k + 1]);
    s.end = u[k + 1];
    for (double off : samples) {
      if (std::abs(off - u[k + 1]) <= g.tol) s.ends_sample = true;
    }
    s.cls = SegmentClassOf(s, &plan);
    plan.segments.push_back(s);
  }
  return plan;
}

// The camera's twist above ServoOptions::camera_band_hz (control/band_rms.h), from the true
// motion, leaving out the motion before skip_s (the piece that spans it is cut there).
class CameraBand final : public MotionSink {
 public:
  CameraBand(double cutoff_hz, double skip_s, double tol)
      : v_({cutoff_hz}), w_({cutoff_hz}), skip_(skip_s), tol_(tol) {}
  void OnMotion(const Eigen::Vector3d& v, const Eigen::Vector3d& w, double dt) override {
    t_ += dt;
    const double after = t_ - skip_;  // of this piece, after skip_s
    if (after <= tol_) return;
    const double keep = after >= dt - tol_ ? dt : after;
    v_.Add(v, keep);
    w_.Add(w, keep);
  }
  double RmsV() const { return v_.Rms(); }
  double RmsW() const { return w_.Rms(); }

 private:
  HighPassRms v_, w_;
  double skip_, tol_;
  double t_ = 0.0;  // the motion's time so far
};

// Where the band's motion comes from: the plant's report, the commanded pieces (the
// free-flying camera follows them exactly) or each piece's pose change (plant.h).
enum class BandSource { kPlant, kCommanded, kPoseChange };

struct Pending {
  Measurement m;
  double captured = 0.0;
  double available = 0.0;
  Pose odometry_at_capture;  // commanded motion integrated from t = 0 to the capture
};

// One run of the loop. The steps, per vision period: capture (at the period start, or
// every tick), receive what the latency lets through, refresh the command, then advance
// the plant piece by piece, recording the centre at tick ends and sample instants.
class ServoLoop {
 public:
  // plans: one, or one per pulse shift (ServoOptions::pulse_phase_seed).
  ServoLoop(const std::vector<PeriodPlan>& plans, const std::vector<Eigen::Vector3d>& points_Cs,
            const ServoOptions& o, PoseSource* source, Plant* plant, TickObserver* observer,
            CentreSink* centres, const ChannelSchedule& sv, const ChannelSchedule& sw)
      : plans_(plans),
        plan_(&plans.front()),
        phase_rng_(o.pulse_phase_seed),
        points_Cs_(points_Cs),
        o_(o),
        source_(source),
        plant_(plant),
        observer_(observer),
        centres_(centres),
        class_exp_(plans.front().classes.size()),
        mean_gain_v_(sv.MeanGain()),
        mean_gain_w_(sw.MeanGain()) {
    if (o.visibility.strategy != Visibility::kNone) {
      guard_.emplace(o.visibility, *o.camera, points_Cs, o.feature_radii_m,
                     std::max(mean_gain_v_, mean_gain_w_));
    }
    if (o.camera_band_hz > 0.0) {
      band_.emplace(o.camera_band_hz, o.camera_band_skip_ticks * o.time.ts, 1e-9 * o.time.ts);
    }
  }

  RunResult Run(const Pose& X_CsC0);

 private:
  const Pose& X() const { return plant_->X_CsC(); }
  bool NeedsOdometry() const {
    return o_.refresh == PoseRefresh::kPredict || o_.lost == LostPolicy::kPredict;
  }
  // The piece exponentials are needed: for the odometry, or for a filter fed the commands.
  bool NeedsExponentials() const {
    return NeedsOdometry() || (filter_ != nullptr && !filter_->UsesSensedMotion());
  }
  void FeedFilter(double t_end, const Pose& commanded);
  bool Polynomial() const {
    return o_.refresh == PoseRefresh::kPoly1 || o_.refresh == PoseRefresh::kPoly2;
  }
  Pose Extrapolated(double t) const;
  bool CurrentInvalidWhilePredicting() const {
    return o_.lost == LostPolicy::kPredict && have_current_ && !current_.valid;
  }
  void Capture(double t);
  bool Receive(double t);
  void UpdateCommand(bool tick_instant);
  bool StopLost(double t);
  bool RunPeriod(long j);
  void FillRecord(TickRecord* rec) const;
  void StartTick();
  bool AdvanceSegment(const Segment& s, double t0, bool use_cache);
  bool EndTick();
  void Finish();
  Eigen::Vector2d EmitCentre(bool tick);
  bool ErrorsOk(const Pose& X) const { return GoalReached(X) >= 0; }
  // The goal X is within the threshold of: 0 for X_C*C = I, k for goal_twins[k − 1], −1 none.
  int GoalReached(const Pose& X) const {
    const auto near = [&](const Pose& E) {
      const ErrorNorms e = ErrorNormsOf(E);
      return e.translation_m <= o_.converge_threshold && e.rotation_rad <= o_.converge_threshold;
    };
    if (near(X)) return 0;
    for (std::size_t k = 0; k < o_.goal_twins.size(); ++k) {
      if (near(o_.goal_twins[k].inverse() * X)) return static_cast<int>(k) + 1;
    }
    return -1;
  }
  Eigen::Vector2d EstimatedCentre() const {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return has_estimate_ ? FeatureCentre(estimate_, points_Cs_) : Eigen::Vector2d(nan, nan);
  }

  const std::vector<PeriodPlan>& plans_;
  const PeriodPlan* plan_;     // this period's
  std::mt19937_64 phase_rng_;  // draws each period's pulse shift (random phase)
  const std::vector<Eigen::Vector3d>& points_Cs_;
  const ServoOptions& o_;
  PoseSource* source_;
  PoseFilter* filter_ = nullptr;  // the source's, if it filters
  Pose sensed_;                   // the plant's sensed pose after the last piece (filter_)
  Plant* plant_;
  TickObserver* observer_;
  CentreSink* centres_;

  RunResult r_;
  Pose odometry_;  // product of all commanded exponentials (kPredict)
  // The odometry at the end of each piece of the last second, for a measurement stamped
  // before its capture (mid-exposure): geodesic between pieces, exact (constant twists).
  // Kept only once a source has stamped a measurement so (an exposing camera does from its
  // first frame, at t = 0); other runs' ticks do no logging.
  struct Odometry {
    double t;
    Pose X;
  };
  std::deque<Odometry> odometry_log_;
  void LogOdometry(double t) {
    if (odometry_log_.empty()) return;
    odometry_log_.push_back({t, odometry_});
    while (odometry_log_.size() > 2 && odometry_log_[1].t < t - 1.0) odometry_log_.pop_front();
  }
  Pose OdometryAt(double t) const {
    if (t <= odometry_log_.front().t) return odometry_log_.front().X;
    for (std::size_t i = 1; i < odometry_log_.size(); ++i) {
      const Odometry& a = odometry_log_[i - 1];
      const Odometry& b = odometry_log_[i];
      if (t > b.t) continue;
      const Vector6d xi = (a.X.inverse() * b.X).Log();
      const double f = (t - a.t) / (b.t - a.t);
      return a.X * Pose::Exp(f * xi.head<3>(), f * xi.tail<3>(), 1.0);
    }
    return odometry_;
  }
  std::deque<Pending> pending_;
  bool have_current_ = false, have_valid_ = false;
  Measurement current_;  // latest measurement received (valid or not)
  Pending last_valid_;   // latest valid one, with its odometry
  UnitCommand cmd_;      // zero until a valid measurement arrives
  Pose estimate_;        // what cmd_ was computed from
  bool has_estimate_ = false;
  std::vector<Pose> class_exp_;  // commanded exponential of each piece class (odometry)
  // Keeping the features in view (control/visibility.h): the guard, the channels' mean gains
  // it works with, and whether the command in force is a constrained one.
  std::optional<VisibilityGuard> guard_;
  double mean_gain_v_, mean_gain_w_;
  bool constrained_ = false;
  // The visibility and path measures (RunResult), at the tick ends.
  Pose X_last_tick_;
  void MeasurePath();
  void MeasureChannels();
  void MeasureBorder();

  // Per-tick accumulation for the observer.
  TickRecord rec_;
  Eigen::Vector3d sum_v_ = Eigen::Vector3d::Zero(), sum_w_ = Eigen::Vector3d::Zero();
  double sum_gv_ = 0.0, sum_gw_ = 0.0;
  int tick_ = 0;
  // The camera's twist above ServoOptions::camera_band_hz, where it comes from, and the pose
  // before the current piece (BandSource::kPoseChange).
  std::optional<CameraBand> band_;
  BandSource band_source_ = BandSource::kPlant;
  Pose X_piece_start_;
  void StartBand();
  void BandPiece(const Eigen::Vector3d& v, const Eigen::Vector3d& w, double tau);
  // Polynomial holds: the last valid measurements, newest first, each with its capture
  // time and its offset from the newest in the Lie algebra, ξ = Log(X_newest⁻¹ X) (set once
  // per measurement, not per tick); and the instant UpdateCommand refreshes for.
  struct Held {
    double t = 0.0;
    Pose X;
    Vector6d xi = Vector6d::Zero();
  };
  void Remember(double t, const Pose& X);
  std::deque<Held> history_;
  double now_ = 0.0;
};

void ServoLoop::Capture(double t) {
  Pending p;
  p.m = source_->Measure(t, X());
  p.captured = t;
  p.available = t + o_.latency_frames * o_.time.tbar;
  if (p.m.t_capture < t && odometry_log_.empty()) odometry_log_.push_back({t, odometry_});
  p.odometry_at_capture = p.m.t_capture < t ? OdometryAt(p.m.t_capture) : odometry_;
  ++r_.frames;
  if (!p.m.valid) ++r_.frames_invalid;
  pending_.push_back(p);
}

// Takes the measurements available at t; returns false when the loop must stop.
bool ServoLoop::Receive(double t) {
  const double eps = 1e-9 * o_.time.ts;
  while (!pending_.empty() && pending_.front().available <= t + eps) {
    current_ = pending_.front().m;
    have_current_ = true;
    if (filter_) filter_->Correct(t, current_);
    if (current_.valid) {
      last_valid_ = pending_.front();
      have_valid_ = true;
      if (Polynomial()) Remember(last_valid_.m.t_capture, last_valid_.m.X_CsC);
    }
    pending_.pop_front();
    if (!current_.valid && o_.lost == LostPolicy::kStop) return false;
  }
  return true;
}

void ServoLoop::Remember(double t, const Pose& X) {
  history_.push_front({t, X, Vector6d::Zero()});
  if (history_.size() > 3) history_.pop_back();
  const Pose X0_inv = X.inverse();
  for (std::size_t i = 1; i < history_.size(); ++i) {
    history_[i].xi = (X0_inv * history_[i].X).Log();
  }
}

// The polynomial hold's pose at t (servo.h): Lagrange in the Lie algebra about the latest.
Pose ServoLoop::Extrapolated(double t) const {
  const int order = std::min<int>(o_.refresh == PoseRefresh::kPoly2 ? 2 : 1,
                                  static_cast<int>(history_.size()) - 1);
  const double t0 = history_[0].t;
  if (order < 1) return history_[0].X;
  Vector6d phi = Vector6d::Zero();
  for (int i = 1; i <= order; ++i) {
    double L = (t - t0) / (history_[i].t - t0);
    for (int j = 1; j <= order; ++j) {
      if (j != i) L *= (t - history_[j].t) / (history_[i].t - history_[j].t);
    }
    phi += L * history_[i].xi;
  }
  return history_[0].X * Pose::Exp(phi.head<3>(), phi.tail<3>(), 1.0);
}

void ServoLoop::UpdateCommand(bool tick_instant) {
  if (filter_) {
    if (!filter_->HasEstimate()) return;
    if (!tick_instant && o_.refresh == PoseRefresh::kHold && !CurrentInvalidWhilePredicting()) {
      return;
    }
    estimate_ = filter_->Estimate();
  } else if (!have_valid_) {
    return;
  } else if (Polynomial()) {
    estimate_ = Extrapolated(now_);
  } else if (o_.refresh == PoseRefresh::kPredict || CurrentInvalidWhilePredicting()) {
    estimate_ = last_valid_.m.X_CsC * (last_valid_.odometry_at_capture.inverse() * odometry_);
  } else {
    if (!tick_instant && o_.refresh == PoseRefresh::kHold) return;
    estimate_ = last_valid_.m.X_CsC;
  }
  cmd_ = DecoupledPbvs(estimate_);
  if (guard_) {
    const VisibilityGuard::Outcome g =
        guard_->Constrain(estimate_, cmd_, mean_gain_v_, mean_gain_w_);
    cmd_ = g.command;
    constrained_ = g.active;
    if (g.infeasible) ++r_.visibility_infeasible;
  }
  if (!has_estimate_) {
    // ω̂ = −λ θu of the estimate (or the constrained one): toward −u₀ is the short way round
    // when θ₀ < π.
    const Eigen::Vector3d tu0 = X().ThetaU();
    const double along = cmd_.w_hat.dot(tu0);
    if (tu0.norm() > 0.0 && along != 0.0) r_.first_turn = along < 0.0 ? 1 : -1;
  }
  has_estimate_ = true;
}

// Records the lost-policy stop at t; always returns false (the loop stops).
bool ServoLoop::StopLost(double t) {
  r_.status = RunStatus::kFeaturesLost;
  r_.message = "measurement invalid at t=" + std::to_string(t) + " s (lost policy: stop)";
  return false;
}

// One vision period j; returns false when the run ends.
bool ServoLoop::RunPeriod(long j) {
  const double t0 = static_cast<double>(j) * o_.time.tbar;
  const bool refresh_each_tick = o_.refresh != PoseRefresh::kHold;
  const bool every_frame =
      !refresh_each_tick || o_.refresh == PoseRefresh::kPredict || Polynomial();
  if (every_frame) Capture(t0);
  if (!Receive(t0)) return StopLost(t0);
  now_ = t0;
  if (plans_.size() > 1) {  // random pulse phase: this period's shift, in whole ticks
    plan_ = &plans_[phase_rng_() % plans_.size()];
    class_exp_.resize(plan_->classes.size());
  }
  UpdateCommand(true);
  // Held command: every piece of a class has the same exponential this period.
  const bool use_cache = o_.refresh == PoseRefresh::kHold && !CurrentInvalidWhilePredicting();
  if (use_cache && NeedsExponentials()) {
    for (std::size_t c = 0; c < plan_->classes.size(); ++c) {
      const SegmentClass& sc = plan_->classes[c];
      class_exp_[c] = Pose::Exp(sc.gain_v * cmd_.v_hat, sc.gain_w * cmd_.w_hat, sc.dur);
    }
  }
  for (const Segment& s : plan_->segments) {
    if (s.starts_tick) {
      const double t_start = t0 + (s.end - s.dur);
      if (o_.refresh == PoseRefresh::kEveryTick) Capture(t_start);
      if (refresh_each_tick || !use_cache) {
        if (!Receive(t_start)) return StopLost(t_start);
        now_ = t_start;
        UpdateCommand(false);
      }
      StartTick();
    }
    if (!AdvanceSegment(s, t0, use_cache)) return false;
  }
  return true;
}

// The state at the current tick instant, for the observer (the twist and gain means are
// filled in at the tick's end).
void ServoLoop::FillRecord(TickRecord* rec) const {
  rec->index = tick_;
  rec->t = tick_ * o_.time.ts;
  rec->X_CsC = X();
  rec->has_estimate = has_estimate_;
  rec->X_CsC_estimate = estimate_;
  rec->measurement = have_current_ ? &current_ : nullptr;
  rec->plant_values.clear();
  plant_->AppendTraceValues(&rec->plant_values);
}

void ServoLoop::StartTick() {
  if (observer_) FillRecord(&rec_);
}

// Before the plant's Reset: the plant reports its motion to the band, or the loop does.
void ServoLoop::StartBand() {
  if (!band_) return;
  if (plant_->SetMotionSink(&*band_)) {
    band_source_ = BandSource::kPlant;
  } else {
    band_source_ = dynamic_cast<FreeFlyingCamera*>(plant_) != nullptr ? BandSource::kCommanded
                                                                      : BandSource::kPoseChange;
  }
}

// The motion of the piece just advanced (twist (v, w) commanded for tau), unless the plant
// reported it.
void ServoLoop::BandPiece(const Eigen::Vector3d& v, const Eigen::Vector3d& w, double tau) {
  if (band_source_ == BandSource::kCommanded) {
    band_->OnMotion(v, w, tau);
  } else if (band_source_ == BandSource::kPoseChange) {
    const Vector6d xi = (X_piece_start_.inverse() * X()).Log() / tau;
    band_->OnMotion(xi.head<3>(), xi.tail<3>(), tau);
    X_piece_start_ = X();
  }
}

// Moves the plant over one piece; returns false when the run ends.
bool ServoLoop::AdvanceSegment(const Segment& s, double t0, bool use_cache) {
  const Eigen::Vector3d v = s.gain_v * cmd_.v_hat, w = s.gain_w * cmd_.w_hat;
  // With the held command a piece takes its class's duration (equal to 1e-15 s), so that
  // equal pieces integrate to bit-identical motions.
  const double tau = use_cache ? plan_->classes[s.cls].dur : s.dur;
  const PlantFault fault = plant_->Advance(v, w, tau);
  if (band_ && fault == PlantFault::kNone) BandPiece(v, w, tau);
  source_->Moved(t0 + s.end, X());
  if (NeedsExponentials()) {
    const Pose E = use_cache ? class_exp_[s.cls] : Pose::Exp(v, w, tau);
    if (NeedsOdometry()) {
      odometry_ = odometry_ * E;
      LogOdometry(t0 + s.end);
    }
    if (filter_) FeedFilter(t0 + s.end, E);
  } else if (filter_) {
    FeedFilter(t0 + s.end, Pose());
  }
  if (fault != PlantFault::kNone) {
    r_.status = fault == PlantFault::kJointLimit ? RunStatus::kJointLimit
                : fault == PlantFault::kSingular ? RunStatus::kSingular
                                                 : RunStatus::kDiverged;
    r_.message = plant_->FaultMessage();
    if (r_.message.empty()) r_.message = std::string("plant fault: ") + NameOf(fault);
    return false;
  }
  if (observer_) {
    sum_v_ += v * s.dur;
    sum_w_ += w * s.dur;
    sum_gv_ += s.gain_v * s.dur;
    sum_gw_ += s.gain_w * s.dur;
  }
  if (s.ends_sample) {
    const double t_end = t0 + s.end;
    if (t_end <= o_.max_ticks * o_.time.ts + 1e-9 * o_.time.ts) {
      if (o_.keep_centres) r_.t_samples.push_back(t_end);
      EmitCentre(false);
    }
  }
  return s.ends_tick ? EndTick() : true;
}

// The centre now (true and estimated) to the result and the sink.
Eigen::Vector2d ServoLoop::EmitCentre(bool tick) {
  const Eigen::Vector2d p = FeatureCentre(X(), points_Cs_);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Eigen::Vector2d p_est = o_.record_estimates ? EstimatedCentre() : Eigen::Vector2d(nan, nan);
  if (o_.keep_centres) {
    (tick ? r_.p_ticks : r_.p_samples).push_back(p);
    if (o_.record_estimates)
      (tick ? r_.p_ticks_estimated : r_.p_samples_estimated).push_back(p_est);
  }
  if (centres_ != nullptr) {
    if (tick) {
      centres_->OnTickCentre(p, p_est);
    } else {
      centres_->OnSampleCentre(p, p_est);
    }
  }
  return p;
}

// The end of a control tick: records, convergence, divergence, run length.
bool ServoLoop::EndTick() {
  const double ts = o_.time.ts;
  ++tick_;
  const Eigen::Vector2d p = EmitCentre(true);
  if (observer_) {
    rec_.v = sum_v_ / ts;
    rec_.w = sum_w_ / ts;
    rec_.gain_v = sum_gv_ / ts;
    rec_.gain_w = sum_gw_ / ts;
    observer_->OnTick(rec_);
    sum_v_.setZero();
    sum_w_.setZero();
    sum_gv_ = sum_gw_ = 0.0;
  }
  const bool ok = ErrorsOk(X());
  if (ok && r_.convergence_time_s < 0.0) r_.convergence_time_s = tick_ * ts;
  if (!ok) r_.convergence_time_s = -1.0;  // must stay converged
  if (constrained_) ++r_.visibility_active_ticks;
  if (o_.camera) {  // the visibility measures, only where a camera asks for them
    MeasurePath();
    MeasureBorder();
  } else {
    MeasureChannels();
  }
  const double et = X().translation().norm();
  if (!std::isfinite(et) || !X().rotation().allFinite() || et > o_.diverge_translation_m) {
    r_.status = RunStatus::kDiverged;
    r_.message = "translation error " + std::to_string(et) + " m exceeds the limit";
    return false;
  }
  if (!p.allFinite()) {  // a feature point reached the camera's focal plane
    r_.status = RunStatus::kDiverged;
    r_.message = "at t=" + std::to_string(tick_ * ts) +
                 " s a feature point lies in the camera's focal plane (no image)";
    return false;
  }
  return !(tick_ >= o_.max_ticks || (o_.stop_on_converge && ok));
}

// The path since the last tick end, the rotation excursion and each channel's convergence.
void ServoLoop::MeasurePath() {
  const Pose step = X_last_tick_.inverse() * X();
  r_.path_length_m += (X().translation() - X_last_tick_.translation()).norm();
  r_.rotation_path_rad += step.ThetaU().norm();
  X_last_tick_ = X();
  MeasureChannels();
}

// Each channel's convergence with the pose now, at tick_ · Ts (a tick's end, or where a
// plant fault stopped the run inside a tick).
void ServoLoop::MeasureChannels() {
  const ErrorNorms e = ErrorNormsOf(X());
  r_.rotation_excursion_rad = std::max(r_.rotation_excursion_rad, e.rotation_rad);
  const double t = tick_ * o_.time.ts, thr = o_.converge_threshold;
  double& tv = r_.convergence_time_translation_s;
  double& tw = r_.convergence_time_rotation_s;
  tv = e.translation_m <= thr ? (tv < 0.0 ? t : tv) : -1.0;
  tw = e.rotation_rad <= thr ? (tw < 0.0 ? t : tw) : -1.0;
}

// The least distance of the true features' outlines to the image border so far (px).
void ServoLoop::MeasureBorder() {
  const Eigen::Matrix3d Rt = X().rotation().transpose();
  double least =
      std::isnan(r_.min_border_px) ? std::numeric_limits<double>::infinity() : r_.min_border_px;
  for (std::size_t j = 0; j < points_Cs_.size(); ++j) {
    const Eigen::Vector3d p = Rt * (points_Cs_[j] - X().translation());
    const double r = o_.feature_radii_m.empty() ? 0.0 : o_.feature_radii_m[j];
    least = std::min(least, FeatureBorderDistancePx(*o_.camera, p, r));
  }
  r_.min_border_px = least;
}

void ServoLoop::Finish() {
  r_.ticks = tick_;
  r_.X_CsC_final = X();
  r_.visibility = o_.visibility.strategy;
  MeasureChannels();  // a run stopped inside a tick by a plant fault ends where it stopped
  if (r_.message.empty()) {
    const int goal = GoalReached(X());
    r_.status = goal >= 0 ? RunStatus::kConverged : RunStatus::kTimeLimit;
    r_.twin_reached = std::max(goal, 0);
  }
  r_.plant_summary = plant_->SummaryFields();
  if (band_) {
    r_.camera_band_rms_v = band_->RmsV();
    r_.camera_band_rms_w = band_->RmsW();
    if (band_source_ == BandSource::kPlant) plant_->SetMotionSink(nullptr);
  }
  if (observer_) {
    TickRecord last;
    FillRecord(&last);
    observer_->OnTick(last);
  }
}

// The piece just advanced, to the filter: its commanded motion, or the plant's sensed one.
void ServoLoop::FeedFilter(double t_end, const Pose& commanded) {
  if (!filter_->UsesSensedMotion()) {
    filter_->Predict(t_end, commanded);
    return;
  }
  Pose now;
  PULSEVS_CHECK(plant_->SensedPose(&now));
  filter_->Predict(t_end, sensed_.inverse() * now);
  sensed_ = now;
}

RunResult ServoLoop::Run(const Pose& X_CsC0) {
  StartBand();
  plant_->Reset(X_CsC0);
  filter_ = source_->filter();
  if (filter_ && filter_->UsesSensedMotion() && !plant_->SensedPose(&sensed_)) {
    throw InputError(
        "servo: the pose filter predicts from the sensed motion, but the plant senses none; "
        "expected motion: commanded");
  }
  X_piece_start_ = X();
  X_last_tick_ = X();
  {
    const ErrorNorms e0 = ErrorNormsOf(X());
    r_.rotation_excursion_rad = e0.rotation_rad;
    if (e0.translation_m <= o_.converge_threshold) r_.convergence_time_translation_s = 0.0;
    if (e0.rotation_rad <= o_.converge_threshold) r_.convergence_time_rotation_s = 0.0;
  }
  if (o_.camera) MeasureBorder();
  source_->Moved(0.0, X());
  if (o_.keep_centres) r_.p_ticks.reserve(o_.max_ticks);
  if (ErrorsOk(X())) r_.convergence_time_s = 0.0;
  if (o_.max_ticks > 0) {
    for (long j = 0; RunPeriod(j); ++j) {
    }
  }
  Finish();
  return std::move(r_);
}

}  // namespace

RunResult RunServo(const Pose& X_CsC0, const ChannelSchedule& sv, const ChannelSchedule& sw,
                   const std::vector<Eigen::Vector3d>& points_Cs, const ServoOptions& o,
                   PoseSource* source, TickObserver* observer, Plant* plant, CentreSink* centres) {
  const std::string problem = o.Validate();
  if (!problem.empty()) throw InputError("servo options: " + problem);
  const int M = o.time.TicksPerPeriod();
  if (sv.pulses() > M || sw.pulses() > M || std::abs(sv.period() - o.time.tbar) > 1e-12 ||
      std::abs(sw.period() - o.time.tbar) > 1e-12) {
    throw InputError("servo: gain schedules do not match the time base");
  }
  PULSEVS_CHECK(source != nullptr && !points_Cs.empty());
  if (!o.feature_radii_m.empty() && o.feature_radii_m.size() != points_Cs.size()) {
    throw InputError("servo: " + std::to_string(o.feature_radii_m.size()) + " feature radii for " +
                     std::to_string(points_Cs.size()) + " points");
  }
  if (!FeatureCentre(X_CsC0, points_Cs).allFinite()) {
    const Eigen::Vector3d t = X_CsC0.translation(), tu = X_CsC0.ThetaU();
    std::ostringstream os;
    os << "initial pose X_C*C0 = [" << t.x() << ", " << t.y() << ", " << t.z() << ", " << tu.x()
       << ", " << tu.y() << ", " << tu.z()
       << "]: a feature point lies in the camera's focal plane (the target is seen edge-on "
          "through the optical centre); expected a pose that sees the target";
    throw InputError(os.str());
  }
  std::vector<PeriodPlan> plans;
  const int shifts = o.pulse_phase_seed != 0 ? M : 1;
  for (int k = 0; k < shifts; ++k) plans.push_back(MakePlan(sv, sw, o, k));
  FreeFlyingCamera free_flying;
  ServoLoop loop(plans, points_Cs, o, source, plant ? plant : &free_flying, observer, centres, sv,
                 sw);
  return loop.Run(X_CsC0);
}

}  // namespace pulsevs::control
