#pragma once
// A servoing experiment: gain tuning from the initial error, then one run per modulation
// mode (gain, pwm, pfm, pfm-grid) from the same initial pose, and the ripple indices of
// each modulated run against the gain-tuning run, in both conventions (ripple.h).
//
// The paper scenario (spec §7) is the default: 4 points on a 0.1 m square, desired pose
// X_C*T = (I, (0, 0, D)) with D = 0.5 m, λ = 1 s⁻¹, e_N = 1e-3, round-to-nearest duty,
// Ts = 2 ms, T̄ = 40 ms, command held for T̄, and a run of exactly the N ticks of eq. 15.
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "control/gain_tuning.h"
#include "control/ripple.h"
#include "control/schedule.h"
#include "control/servo.h"
#include "control/visibility.h"
#include "core/pose.h"
#include "core/settings.h"

namespace pulsevs::control {

struct ExperimentOptions {
  std::vector<Eigen::Vector3d> points_T;  // feature points in T; empty: the paper square
  double target_side_m = 0.1;             // side of the paper square (when points_T empty)
  double depth_m = 0.5;                   // D
  // The target's plate symmetries X_TT' (core/target.h TargetSymmetry; not a scenario key):
  // each run also converges to the goal's twins (GoalTwins).
  std::vector<Pose> plate_symmetries;
  TimeBase time;
  double lambda = 1.0;
  double e_final = 1e-3;
  Quantization quantization = Quantization::kNearest;
  PoseRefresh refresh = PoseRefresh::kHold;
  LostPolicy lost = LostPolicy::kHoldLast;
  int latency_frames = 0;
  // Run length: exactly the N ticks of eq. 15 (the paper) when max_time_s <= 0, otherwise
  // max_time_s, optionally stopping once converged.
  double max_time_s = 0.0;
  bool stop_on_converge = false;
  // Measure each run's camera twist above half the frame rate, 1/(2 T̄) (RunResult::
  // camera_band_rms_*): the ripple the pulses put into the camera's motion.
  // The first kCameraBandSkipPeriods frame periods are left out (the start from rest).
  bool measure_camera_band = false;
  // ServoOptions::pulse_phase_seed: 0 locks the pulses to the frames (the paper), else a
  // random whole-tick shift of each period's pulses from this seed.
  std::uint64_t pulse_phase_seed = 0;
  // "converged" means both true error norms are at most this at the end of the run (m
  // and rad); 0 means 2·e_final: the discrete model of eq. 13 reaches e_N at tick N, the
  // continuous-time camera a little later, so a run of exactly N ticks ends just above e_N.
  double converge_threshold = 0.0;
  double ConvergeThreshold() const {
    return converge_threshold > 0.0 ? converge_threshold : 2.0 * e_final;
  }
  std::vector<Modulation> modes = {Modulation::kGain, Modulation::kPwm, Modulation::kPfm};
  // Duty cycles fixed by hand instead of tuned (0: tuned); multiples of Ts/T̄ in (0, 1].
  double duty_v = 0.0, duty_w = 0.0;
  // Keeping the features in view (control/visibility.h; the control.visibility* keys), and
  // the camera whose image bounds them (not a key: sim resolves visibility.camera or the
  // vision section's). With a camera every run makes RunResult's visibility measures.
  VisibilityOptions visibility;
  std::optional<PinholeCamera> camera;
  // The features' radii (m), one per point of PointsT() (not a key: sim takes the target's
  // disc radii; empty: points).
  std::vector<double> feature_radii_m;

  std::string Validate() const;

  // The scenario keys of these options (core/settings.h): target.side_m, desired_depth_m,
  // time.*, control.*, run.* and modes. Cross-field rules (tbar a multiple of ts, duty
  // cycles multiples of ts/tbar, the run's tick count) are Validate()'s.
  template <class Archive>
  void Serialize(Archive* a) {
    a->Section("target", "the built-in square target (without a vision section)", [&](auto* s) {
      s->Visit(settings::Setting("side_m", &target_side_m)
                   .Above(0)
                   .Unit("m")
                   .Doc("side of the paper's 4-point square"));
    });
    a->Visit(settings::Setting("desired_depth_m", &depth_m)
                 .Above(0)
                 .Unit("m")
                 .Doc("D: the desired pose is X_C*T = (I, (0, 0, D))"));
    a->Section("time", "the two clocks of the loop", [&](auto* s) { time.Serialize(s); });
    a->Section("control", "the control law, its modulation and the pose it is fed",
               [&](auto* s) { SerializeControl(s); });
    a->Section("run", "run length", [&](auto* s) { SerializeRun(s); });
    a->Visit(
        settings::Setting("modes", &modes)
            .Rule(&ModesProblem)
            .Doc("the runs of an experiment, each at most once (gain is the ripple reference)"));
  }
  template <class Archive>
  void SerializeControl(Archive* a) {
    using settings::Setting;
    a->Visit(Setting("lambda", &lambda).Above(0).Unit("1/s").Doc("λ: gain and pulse amplitude"));
    a->Visit(Setting("e_final", &e_final)
                 .Above(0)
                 .Unit("m, rad")
                 .Doc("e_N: the common final error of the gain tuning (eq. 15)"));
    a->Visit(Setting("quantization", &quantization).Doc("rounding of the tuned duty cycles"));
    a->Visit(Setting("duty_v", &duty_v)
                 .Min(0)
                 .Max(1)
                 .Doc("translation duty cycle: 0 = tuned, else a multiple of ts/tbar in (0, 1]"));
    a->Visit(Setting("duty_w", &duty_w)
                 .Min(0)
                 .Max(1)
                 .Doc("rotation duty cycle: 0 = tuned, else a multiple of ts/tbar in (0, 1]"));
    a->Visit(Setting("pose_refresh", &refresh)
                 .Doc("how the pose is refreshed between frames (poly1/poly2: dual-rate polynomial "
                      "holds)"));
    a->Visit(Setting("latency_frames", &latency_frames)
                 .Min(0)
                 .Max(1000)
                 .Unit("frames")
                 .Doc("a measurement reaches the controller this many frames late"));
    a->Visit(Setting("pulse_phase_seed", &pulse_phase_seed)
                 .Min(0)
                 .Max(4294967295.0)
                 .Expect("0 (pulses locked to the frames) or a whole seed up to 2^32 - 1")
                 .Doc("0: pulses locked to the frames (the paper); N: a random phase from seed N"));
    a->Visit(Setting("lost_policy", &lost).Doc("what the controller does on a lost frame"));
    visibility.Serialize(a);
  }
  template <class Archive>
  void SerializeRun(Archive* a) {
    using settings::Setting;
    a->Visit(Setting("max_time_s", &max_time_s)
                 .Min(0)
                 .Max(1e5)
                 .Unit("s")
                 .Expect("0 (the paper's N ticks) to 1e5 s")
                 .Doc("run length; 0: exactly the N ticks of eq. 15"));
    a->Visit(Setting("stop_on_converge", &stop_on_converge).Doc("end a run once it has converged"));
    a->Visit(Setting("converge_threshold", &converge_threshold)
                 .Min(0)
                 .Unit("m, rad")
                 .Expect("0 (2 e_final) or a positive threshold")
                 .Doc("both true error norms at most this at the end: converged; 0 = 2 e_final"));
  }

  // The feature points in T (points_T, or the paper square).
  std::vector<Eigen::Vector3d> PointsT() const;
  // X_C*T = (I, (0, 0, D)).
  Pose X_CsT() const;
  // The goal's twins, X_C*T · S · X_C*T⁻¹ for each plate symmetry S: the camera there sees
  // the plate turned by S, the same image as at the goal (ServoOptions::goal_twins).
  std::vector<Pose> GoalTwins() const;
};

// The paper's initial pose for (φ_XF, φ_YF, φ_Z) in degrees: the camera turns about the
// target centre c = (0, 0, D) at constant distance,
//     R_C*C0 = Rot((φ_XF, φ_YF, 0)) · Rot_z(φ_Z),   p_C*oC0o = c − R_C*C0 c.
inline constexpr int kCameraBandSkipPeriods = 10;

struct PaperCase {
  double phi_xf_deg = 0.0, phi_yf_deg = 0.0, phi_z_deg = 0.0;
};
// "" if every angle is within [-360, 360] deg, else the problem with the values.
std::string PaperCaseProblem(const PaperCase& c);
Pose PaperInitialPose(const PaperCase& c, double depth_m);
// The 12 cases of the paper's Tables 1–2, in table order ((60,10) and (10,60) both).
std::vector<PaperCase> PaperTableCases();

struct ModeRun {
  Modulation mode = Modulation::kGain;
  double duty_v = 1.0, duty_w = 1.0;
  RunResult result;
  // Against the gain-tuning run (zero for the gain run itself).
  RippleIndices ripple_table, ripple_literal;
  // With a pose source hook (the loop through images):
  //  - the same, from the estimated centres (what the controller believes), against the
  //    gain-tuning run with the same source (same noise seed);
  RippleIndices ripple_table_estimated, ripple_literal_estimated;
  //  - the true centres against the ideal, noise-free gain-tuning run (the gain mode
  //    included: its value is the pure estimation-noise effect).
  RippleIndices ripple_table_vs_ideal, ripple_literal_vs_ideal;
  // A symmetric target (ExperimentOptions::plate_symmetries): the goal's twins, and the
  // initial pose's (G · X_C*C0 for each goal twin G: the camera there sees the image seen at
  // X_C*C0), which no image tells from X_C*C0.
  std::vector<Pose> goal_twins, initial_twins;
};

struct ExperimentResult {
  GainTuning tuning;
  int run_ticks = 0;
  std::vector<ModeRun> runs;  // in the order of options.modes
  bool has_estimates =
      false;  // a source hook was given: the *_estimated and *_vs_ideal fields are set
  const ModeRun* Find(Modulation m) const;
};

// Hooks: a pose source (the loop through images) and an observer per mode, and the plant
// that carries the camera (null hooks: the ideal pose, no observer, the free-flying
// camera). The plant hook serves every run of the experiment, the noise-free reference
// gain run included; the plant is Reset at the start of each run.
struct ExperimentHooks {
  std::function<PoseSource*(Modulation)> source;
  std::function<TickObserver*(Modulation)> observer;
  std::function<Plant*(Modulation)> plant;
};

// Gain tuning uses the initial error of X_CsC0. The gain-tuning run is made (and used as
// the ripple reference) whenever a modulated mode is requested, and reported only if
// options.modes lists kGain. Throws InputError on invalid options.
ExperimentResult RunExperiment(const ExperimentOptions& options, const Pose& X_CsC0,
                               const ExperimentHooks& hooks = {});

// Channel schedules for a mode given the tuning.
ChannelSchedule ScheduleFor(Modulation mode, int pulses, const ExperimentOptions& o);

}  // namespace pulsevs::control
