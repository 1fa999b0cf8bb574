#pragma once
// The closed loop at the control period: pose measurements in, a commanded camera twist
// out to the plant (plant.h; by default the exact free-flying camera).
//
// Time base: control period Ts, vision period T̄ = M·Ts. Within each period the gains of
// the two channels follow their ChannelSchedule; the camera's body twist
//     ξ(t) = (g_v(t) v̂, g_ω(t) ω̂),   (v̂, ω̂) = DecoupledPbvs(estimate of X_C*C)
// is piecewise constant over pieces split at every pulse edge, tick boundary and sample
// instant; the plant advances the true pose over each piece (the free-flying camera
// integrates it exactly, X_C*C ← X_C*C · Exp(ξ_k, τ_k)).
//
// Pose refresh (when the command (v̂, ω̂) is recomputed):
//  - kHold (the paper): a measurement is captured at the start of each vision period and
//    the command is held for T̄; only the gains switch inside the period;
//  - kEveryTick: a measurement is captured and the command refreshed every Ts (an ideal
//    fast sensor);
//  - kPredict: measurements every T̄; the command is refreshed every Ts from the last
//    measurement propagated with the twists commanded since the instant it carries
//    (Measurement::t_capture: mid-exposure for a camera that exposes);
//  - kPoly1, kPoly2 (dual-rate polynomial holds): measurements every T̄; the command is
//    refreshed every Ts from the pose extrapolated to the tick by a polynomial of order 1
//    or 2 through the last 2 or 3 valid measurements, on SE(3): with X₀ the latest
//    (captured at t₀) and ξᵢ = Log(X₀⁻¹ Xᵢ) the others (at tᵢ),
//        X̂(t) = X₀ · Exp(Σᵢ ξᵢ Lᵢ(t)),   Lᵢ the Lagrange basis on t₀, t₁ (, t₂) (Lᵢ(t₀) = 0),
//    Newton's backward extrapolation when the captures are T̄ apart. Extrapolated from the
//    capture, it also spans the latency. With fewer measurements, the highest order they
//    allow (order 0: hold).
// A measurement captured at t is used from t + latency_frames·T̄ on. Before the first one
// arrives the camera is held still.
#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "control/plant.h"
#include "control/schedule.h"
#include "control/time_base.h"
#include "control/visibility.h"
#include "core/camera.h"
#include "core/enum_names.h"
#include "core/pose.h"

namespace pulsevs::control {

enum class PoseRefresh { kHold, kEveryTick, kPredict, kPoly1, kPoly2 };
constexpr auto EnumNames(PoseRefresh) {
  return std::to_array<EnumName<PoseRefresh>>({{PoseRefresh::kHold, "hold"},
                                               {PoseRefresh::kEveryTick, "every-tick"},
                                               {PoseRefresh::kPredict, "predict"},
                                               {PoseRefresh::kPoly1, "poly1"},
                                               {PoseRefresh::kPoly2, "poly2"}});
}
// hold|every-tick|predict|poly1|poly2

// What the loop does with an invalid measurement (features lost, PnP failure).
enum class LostPolicy { kHoldLast, kPredict, kStop };
constexpr auto EnumNames(LostPolicy) {
  return std::to_array<EnumName<LostPolicy>>({{LostPolicy::kHoldLast, "hold"},
                                              {LostPolicy::kPredict, "predict"},
                                              {LostPolicy::kStop, "stop"}});
}

// A timestamped estimate of the current camera in the desired camera frame.
struct Measurement {
  double t_capture = 0.0;  // s
  bool valid = false;
  Pose X_CsC;
  int status = 0;  // the source's own status code, logged with the trace
  int frame = -1;  // the source's index of the frame (−1: none)
};

// An estimator of X_C*C that runs at the control rate (a source's PoseSource::filter()): the
// loop reports the camera's motion piece by piece (the commanded twist's exponential, or the
// plant's sensed motion, Plant::SensedPose, when UsesSensedMotion()) and every measurement as
// it is received; the controller then takes the filter's estimate where it would take the
// measurement (kHold: at each period's start; kPredict: every tick).
class PoseFilter {
 public:
  virtual ~PoseFilter() = default;
  // The camera moved by Δ (body frame: X(t) = X(t − τ) · Δ) over the piece ending at t.
  virtual void Predict(double t, const Pose& delta) = 0;
  // A measurement received at t (valid or not; m.t_capture ≤ t).
  virtual void Correct(double t, const Measurement& m) = 0;
  virtual bool HasEstimate() const = 0;
  virtual const Pose& Estimate() const = 0;  // at the end of the last piece
  virtual bool UsesSensedMotion() const = 0;
};

// Produces measurements at capture instants. The ideal source returns the true pose; the
// vision loop renders and estimates it.
class PoseSource {
 public:
  virtual ~PoseSource() = default;
  // The measurement delivered at t (X_CsC_true: the true pose at t). Its t_capture is the
  // instant the measurement describes (≤ t: mid-exposure for a camera that exposes).
  virtual Measurement Measure(double t, const Pose& X_CsC_true) = 0;
  // The true pose at t: at t = 0 when a run starts, then at the end of every piece of motion,
  // in time order. A source whose image integrates over an exposure keeps what it needs.
  virtual void Moved(double /*t*/, const Pose& /*X_CsC_true*/) {}
  // The filter the loop feeds and takes its estimates from, if the source has one.
  virtual PoseFilter* filter() { return nullptr; }
};

class IdealPoseSource final : public PoseSource {
 public:
  Measurement Measure(double t, const Pose& X_CsC_true) override {
    return {t, true, X_CsC_true, 0};
  }
};

// One control tick [t, t + Ts): the true pose at t and the means over the tick of the
// applied twist (in C) and of the channel gains. The final record (index == ticks) has
// the final pose and zero twist.
struct TickRecord {
  int index = 0;
  double t = 0.0;
  Pose X_CsC;
  Eigen::Vector3d v = Eigen::Vector3d::Zero(), w = Eigen::Vector3d::Zero();
  double gain_v = 0.0, gain_w = 0.0;
  // The estimate the command at t was computed from (prediction included), if any.
  bool has_estimate = false;
  Pose X_CsC_estimate;
  // The latest measurement received by t (valid or not), if any.
  const Measurement* measurement = nullptr;
  // The plant's own trace values at t (Plant::TraceColumns order).
  std::vector<double> plant_values;
};

class TickObserver {
 public:
  virtual ~TickObserver() = default;
  virtual void OnTick(const TickRecord& record) = 0;
};

// Receives the centre p of the visual features as the run produces it, in time order: at
// the end of every control tick and at every sample instant. p_estimated is the centre
// from the estimate in force (NaN before the first estimate, or without record_estimates).
class CentreSink {
 public:
  virtual ~CentreSink() = default;
  virtual void OnTickCentre(const Eigen::Vector2d& p, const Eigen::Vector2d& p_estimated) = 0;
  virtual void OnSampleCentre(const Eigen::Vector2d& p, const Eigen::Vector2d& p_estimated) = 0;
};

struct ServoOptions {
  TimeBase time;
  PoseRefresh refresh = PoseRefresh::kHold;
  LostPolicy lost = LostPolicy::kHoldLast;
  int latency_frames = 0;
  int max_ticks = 0;  // run length in control ticks
  // The run is "converged" when both true error norms are ≤ this at the end; the
  // convergence time is the first tick at which they are.
  double converge_threshold = 1e-3;
  // Stop as soon as converged (otherwise run all max_ticks).
  bool stop_on_converge = false;
  // Declared diverged when the true translation error exceeds this (m) or turns non-finite.
  double diverge_translation_m = 100.0;
  // Instants within each period, in (0, T̄], at which the centre p is recorded in
  // addition to the tick ends (e.g. the PFM pulse periods k·T̄/n).
  std::vector<double> sample_offsets;
  // Also record the centre computed from the estimate in force (what the controller
  // believes) at the ticks and samples: RunResult::p_ticks_estimated, p_samples_estimated.
  bool record_estimates = false;
  // Keep the centres in RunResult (p_ticks, p_samples, ...). Off, a run's memory does not
  // depend on its length: the centres only go to the CentreSink.
  bool keep_centres = true;
  // 0: the pulses are phase-locked to the frames (the paper). Else each vision period's
  // pulses and sample instants are shifted by a whole number of ticks k ∈ [0, M), wrapping
  // round the period's end, k drawn per period by std::mt19937_64(pulse_phase_seed) as
  // draw % M (the same sequence for every mode of an experiment, so that the ripple
  // compares the same instants): separates the pulses' dither from their aliasing.
  std::uint64_t pulse_phase_seed = 0;
  // > 0: measure the RMS of the true camera twist above this frequency (Hz; control/
  // band_rms.h), exactly over the true motion, nothing sampled: the plant's own report
  // (Plant::SetMotionSink; the arm's twist at every physics step), the free-flying camera's
  // pieces as commanded, else each piece's pose change: RunResult::camera_band_rms_*.
  double camera_band_hz = 0.0;
  // The first ticks' motion left out of that measure (a carried camera accelerating from rest is a
  // step response, not ripple).
  int camera_band_skip_ticks = 0;
  // Poses X_C*C whose images are the goal's (a symmetric target: X_C*T · S · X_C*T⁻¹ for each
  // plate symmetry S, core/target.h): ending within converge_threshold of one is converged
  // too, RunResult::twin_reached says which.
  std::vector<Pose> goal_twins;
  // Keeping the features in view (control/visibility.h): the strategy and the camera whose
  // image bounds them. With a camera, RunResult's visibility measures are made (any strategy,
  // kNone included); a strategy other than kNone needs one.
  VisibilityOptions visibility;
  std::optional<PinholeCamera> camera;
  // The features' radii (m), one per point of points_Cs (empty: points): the visibility
  // constraint and measures keep their outlines in the image.
  std::vector<double> feature_radii_m;

  std::string Validate() const;
};

// How a run ended. kJointLimit and kSingular are plant faults (a robot that reached a joint
// limit, or a singular configuration where it cannot follow the command).
enum class RunStatus { kConverged, kTimeLimit, kDiverged, kFeaturesLost, kJointLimit, kSingular };
// converged|time_limit|diverged|features_lost|joint_limit|singular
constexpr auto EnumNames(RunStatus) {
  return std::to_array<EnumName<RunStatus>>({{RunStatus::kConverged, "converged"},
                                             {RunStatus::kTimeLimit, "time_limit"},
                                             {RunStatus::kDiverged, "diverged"},
                                             {RunStatus::kFeaturesLost, "features_lost"},
                                             {RunStatus::kJointLimit, "joint_limit"},
                                             {RunStatus::kSingular, "singular"}});
}

struct RunResult {
  RunStatus status = RunStatus::kTimeLimit;
  std::string message;
  int ticks = 0;  // ticks simulated
  Pose X_CsC_final;
  // Centre of the visual features (normalized image plane) at t = i·Ts, i = 1…ticks.
  std::vector<Eigen::Vector2d> p_ticks;
  // Centre at the sample instants t_samples (j·T̄ + offset, within the run).
  std::vector<Eigen::Vector2d> p_samples;
  std::vector<double> t_samples;
  // With record_estimates: the same instants, from the estimate in force (NaN before the
  // first estimate; Ripple() skips those).
  std::vector<Eigen::Vector2d> p_ticks_estimated;
  std::vector<Eigen::Vector2d> p_samples_estimated;
  double convergence_time_s = -1.0;  // < 0: never converged
  int frames = 0;                    // measurements captured
  int frames_invalid = 0;            // of which invalid
  // Which way the run turned: +1 when the first commanded rotation undoes the true initial
  // error θu₀ of X_C*C0 (ω̂·θu₀ < 0), −1 when it turns the other way round, 0 when there was
  // no rotation to command (θ₀ = 0, or no valid measurement). At θ₀ = π the two ways are
  // equally short and the first estimate picks one (the bifurcation of the 180° cases).
  int first_turn = 0;
  // With ServoOptions::camera_band_hz > 0: the RMS of the camera's own twist (v in m/s, ω in
  // rad/s, body frame C) above that frequency, over the run after camera_band_skip_ticks
  // (ServoOptions::camera_band_hz says from what motion); else -1.
  double camera_band_rms_v = -1.0, camera_band_rms_w = -1.0;
  // The goal a converged run reached: 0 the goal X_C*C = I (or not converged), k the twin
  // ServoOptions::goal_twins[k − 1].
  int twin_reached = 0;
  // The visibility strategy that ran (ServoOptions::visibility.strategy).
  Visibility visibility = Visibility::kNone;
  // With ServoOptions::camera: the least distance (px) of any feature's true image (its
  // outline, FeatureBorderDistancePx) to the image border over the run's start and tick ends
  // (< 0: outside; NaN without a camera).
  double min_border_px = std::numeric_limits<double>::quiet_NaN();
  // Ticks whose command the visibility constraint changed (at the refresh in force), and
  // refreshes at which the barrier found no twist meeting every constraint.
  int visibility_active_ticks = 0;
  int visibility_infeasible = 0;
  // The true camera's path over the run, from the poses at the tick ends: with
  // ServoOptions::camera (else 0), the length of the optical centre's path in C* (m) and the
  // angle turned (Σ of each tick's rotation angle, rad); always, the rotation excursion, the
  // largest rotation error ‖θu(t)‖ reached (rad; PBVS's is the initial one).
  double path_length_m = 0.0, rotation_path_rad = 0.0, rotation_excursion_rad = 0.0;
  // Each channel's convergence time: the first tick from which its true error norm stays ≤
  // converge_threshold (< 0: never). The gain tuning makes them equal (eq. 13–17).
  double convergence_time_translation_s = -1.0, convergence_time_rotation_s = -1.0;
  // The plant's summary fields at the end of the run (Plant::SummaryFields).
  std::vector<std::pair<std::string, double>> plant_summary;
};

// Centre of the visual features: mean over points of the normalized projection of
// p_C = X_C*C⁻¹ p_C*, for points given in C*.
Eigen::Vector2d FeatureCentre(const Pose& X_CsC, const std::vector<Eigen::Vector3d>& points_Cs);

// Runs the loop from X_C*C0 (InputError if a feature point lies in the focal plane of C0:
// the centre p has no value there). `points_Cs` are the target's feature points in C* (for the
// centre p). `observer` may be null; `plant` null means the free-flying camera (plant.h);
// `centres`, if given, receives every centre as it is produced.
// Throws InputError on invalid options.
RunResult RunServo(const Pose& X_CsC0, const ChannelSchedule& schedule_v,
                   const ChannelSchedule& schedule_w, const std::vector<Eigen::Vector3d>& points_Cs,
                   const ServoOptions& options, PoseSource* source,
                   TickObserver* observer = nullptr, Plant* plant = nullptr,
                   CentreSink* centres = nullptr);

}  // namespace pulsevs::control
