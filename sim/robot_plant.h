#pragma once
// The robot as the plant of the servo loop (control/plant.h): an eye-in-hand arm carries
// the camera.
//
// Chain: commanded camera twist ξ_C → eq. 22, q̇_cmd = (ᶜV_e ᵉJ_e)⁺ ξ_C with damping and
// speed saturation (control/joint_law.h) → the joint drives and the arm's physics
// (robot/arm.h, step h, 0.5 ms by default) → forward kinematics → the true camera pose
//     X_C*C = X_C*B · X_BE(q) · X_EC.
//
// Multirate: ᵉJ_e (and so A = ᶜV_e ᵉJ_e) is evaluated at the measured joints at the start
// of every control tick Ts (JacobianRefresh::kTick, the default: the robot's own
// information is faster than vision, T̄ = 20 Ts) or at every physics step (kPhysics).
//
// Pieces and physics steps. The loop's pieces of constant twist do not line up with the
// physics step (PFM pulses start at k·T̄/n). Each physics step [k h, (k+1) h) is driven
// by the time-weighted mean of the twists commanded over it (the drive samples a
// zero-order hold of the command), i.e. by (1/h) ∫ ξ_C dt over the step; eq. 22 is applied
// to that mean. The step runs once the pieces have covered it, so X_CsC() is the pose at
// the last completed physics step (it lags the loop's time by less than h; at tick ends,
// multiples of h when Ts is, it is current).
//
// Reset(X_C*C0): the flange must be at X_BE0 = X_C*B⁻¹ · X_C*C0 · X_EC⁻¹; robot::SolveIk
// from home, on home's branch (IkChoice::kNearestSeed: the solution nearest home, joint
// differences modulo 2π): the arm starts as a robot taught from home would (the UR5e elbow
// up, as at home), and the default base placement below keeps the motion around home as it
// says (the best-conditioned solution of the multi-start, robot::SolveIk's default, put the
// UR5e on the other elbow branch). The drives are tuned on the mass matrix at that initial
// configuration (robot/arm_model.h, robot::Arm::Reset). The base placement X_C*B, unless
// given, is chosen at Reset so that the arm's home configuration sits in the middle of the
// motion: the flange at home has the goal's orientation (that of E when C is at C*, X_C*E*
// = X_EC⁻¹) and lies halfway between the flange positions at the start and at the goal. The
// fully decoupled law moves the camera centre on the straight line from its start to C*
// (e_v = c*t_c decays along itself), so the flange stays within half the start–goal
// distance (plus the mount offset |p_EC|) of its home position, each joint travelling both
// ways from a mid-range home. An unreachable start is an InputError.
//
// Faults end the run: a joint reaching a limit → kJointLimit; σ_min(A) below
// singular_sigma (A is the matrix eq. 22 inverts; the damped inverse already blends in
// below the joint law's singular_threshold, so this is the point where the arm cannot
// follow the command at all) → kSingular; a non-finite state or pose → kNonFinite.
//
// Deterministic: the same model, options and command sequence give bit-identical results.
#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "control/joint_law.h"
#include "control/plant.h"
#include "core/enum_names.h"
#include "robot/arm.h"
#include "robot/kinematics.h"

namespace pulsevs::sim {

enum class JacobianRefresh { kTick, kPhysics };
constexpr auto EnumNames(JacobianRefresh) {
  return std::to_array<EnumName<JacobianRefresh>>(
      {{JacobianRefresh::kTick, "tick"}, {JacobianRefresh::kPhysics, "physics"}});
}

// The inverse kinematics of a run's start (Reset): IkChoice::kNearestSeed.
inline robot::IkOptions StartIk() {
  robot::IkOptions o;
  o.choice = robot::IkChoice::kNearestSeed;
  return o;
}

struct RobotPlantOptions {
  robot::ArmOptions arm;      // drive, gravity compensation, friction scale
  Pose X_EC;                  // the camera mount: C in the flange frame E
  std::optional<Pose> X_CsB;  // the base in C*; default: home mid-motion (above)
  JacobianRefresh jacobian_refresh = JacobianRefresh::kTick;
  double ts = 0.002;             // the control tick (the kTick refresh period), s
  control::JointLawOptions law;  // max_speed empty: the model's joint speeds
  double singular_sigma = 1e-3;  // σ_min(A) below this ends the run (kSingular)
  double stuck_speed = 1e-3;     // rad/s or m/s: |q̇_cmd,i| above it is "commanded to move" (and
                                 // |q̇_i| below it while commanded is a slow crossing)
  robot::IkOptions ik = StartIk();  // the start on home's branch (above)
  double hunting_window = 1.0;      // s, the final phase HuntingDetector reads
  std::string source;               // the scenario file, for messages ("" in tests)
  std::string Validate() const;
};

// Stick accounting, per physics step. A joint is commanded to move when |q̇_cmd,i| > the
// threshold (RobotPlantOptions::stuck_speed). True stick: the joint is in the friction
// solve's stick set (robot::ArmStepReport::stuck: q̇⁺_i = 0 exactly) while commanded; a
// stick-slip event: a joint in the stick set at one step and out of it at the next while
// commanded (a breakaway from rest counts). Slow crossings, kept apart: |q̇_i| below the
// threshold while commanded (every slow velocity reversal, stuck or not).
struct StickAccount {
  Eigen::VectorXd stuck_s;                          // per joint, true stick while commanded, s
  Eigen::VectorXi stick_slip;                       // per joint, stuck → slipping while commanded
  Eigen::Array<bool, Eigen::Dynamic, 1> was_stuck;  // the stick set of the previous step
  double any_stuck_s = 0.0;                         // some joint truly stuck while commanded, s
  double slow_s = 0.0;                              // some joint slow while commanded, s

  void Reset(int n);
  void Add(const Eigen::Array<bool, Eigen::Dynamic, 1>& stuck, const Eigen::VectorXd& qd,
           const Eigen::VectorXd& qd_cmd, double threshold, double h);
};

// Hunting as a limit cycle of the quantized joints, over the final phase of a run (the last
// `window` seconds). Each joint's sensed angle θ (robot::Arm::SensedAngles: the motor side on
// an elastic joint) is read as counts c = ⌊θ/Δ⌋ at every physics step (Δ the encoder's
// quantum, robot::EncoderOptions, in the loop or not; a joint with Δ = 0 is not read). A
// reversal: the counts move the other way from the last move (at the count where they turned,
// an extreme of the joint's error about wherever it settles). Per joint over the window: the
// reversals, the amplitude (the largest swing, in counts, between consecutive reversals: the
// peak-to-peak of the cycle), the period (2 (t_last − t_first) / (reversals − 1), from 3
// reversals) and the stick-slip events (StickAccount's, while commanded). A joint hunts when
// it reverses at least kHuntingReversals times in the window (two periods of a cycle); a
// joint that settles, creeps one way or sticks for good reverses at most once or twice.
// Memory: the reversals and events inside the window.
inline constexpr int kHuntingReversals = 4;
struct HuntingDetector {
  Eigen::VectorXd quantum;  // Δ per joint; 0: not read
  double window = 1.0;
  std::vector<std::deque<std::pair<double, long long>>> reversals;  // (t, count at the turn)
  std::vector<std::deque<double>> slips;                            // stick-slip times
  std::vector<long long> count;                                     // the last counts
  std::vector<int> direction;  // of the last move: ±1, 0 before the first
  Eigen::Array<bool, Eigen::Dynamic, 1> was_stuck;

  bool Active() const { return (quantum.array() > 0.0).any(); }
  void Reset(const Eigen::VectorXd& quanta, double window_s, const Eigen::VectorXd& theta0);
  // At the end t of a physics step: the sensed angles and the stick set.
  void Add(double t, const Eigen::VectorXd& theta,
           const Eigen::Array<bool, Eigen::Dynamic, 1>& stuck, const Eigen::VectorXd& qd_cmd,
           double threshold);
  // robot_hunting (1: some joint hunts), robot_hunting_joints, robot_hunting_window_s and
  // per read joint robot_hunting_reversals_i, _amplitude_counts_i, _period_s_i,
  // _stick_slip_i, over [t_end − window, t_end]; none when no joint is read.
  void Fields(double t_end, std::vector<std::pair<std::string, double>>* f) const;
};

// The trace columns of a RobotPlant of n joints (RobotPlant::TraceColumns).
std::vector<std::string> RobotTraceColumns(int n);

// The default base placement for a run from X_C*C0 (above): R_C*B = R_C*E* R_BE(home)ᵀ,
// X_C*B · p_BE(home) = (p_C*E0 + p_C*E*) / 2.
Pose DefaultBasePlacement(const Pose& X_BE_home, const Pose& X_EC, const Pose& X_CsC0);

class RobotPlant final : public control::Plant {
 public:
  // Throws InputError on invalid options.
  RobotPlant(std::shared_ptr<const robot::ArmModel> model, const RobotPlantOptions& options);

  void Reset(const Pose& X_CsC0) override;
  control::PlantFault Advance(const Eigen::Vector3d& v, const Eigen::Vector3d& w,
                              double tau) override;
  const Pose& X_CsC() const override { return X_CsC_; }

  // q_1..q_n, qd_1..qd_n, qd_cmd_1..qd_cmd_n, tau_1..tau_n (the drive torque of the last
  // physics step).
  std::vector<std::string> TraceColumns() const override;
  void AppendTraceValues(std::vector<double>* values) const override;
  // robot_tau_rms (over joints and time), robot_tau_squared_dt (Σ_i ∫τ_i² dt),
  // robot_tau_rms_i, robot_time_stuck_s (some joint truly stuck while commanded to move:
  // StickAccount), robot_time_stuck_s_i, robot_stick_slip_events (all joints),
  // robot_stick_slip_events_i, robot_time_slow_s (slow crossings: what robot_time_stuck_s
  // counted before issue 21),
  // robot_speed_saturated_s (eq. 22's speed scaling active), robot_torque_saturated_s,
  // robot_torque_saturated_fraction (of the run's time), robot_sigma_min (smallest σ_min(A)
  // seen), robot_physics_steps; with the PI drive, the drives as tuned at the initial
  // configuration: robot_drive_bandwidth_hz (−3 dB) and robot_drive_natural_hz (ω_n/2π),
  // one each when every joint has the same, else per joint (_i), and robot_drive_inertia_i
  // (J_i = M_ii(q₀), kg·m² or kg); with an encoder resolution (in the loop or not), the
  // hunting detector's fields (HuntingDetector).
  std::vector<std::pair<std::string, double>> SummaryFields() const override;
  std::string FaultMessage() const override { return fault_message_; }
  // The camera where the encoders put it: X_C*B · X_BE(θ) · X_EC, θ the sensed angles (the
  // motor side on an elastic joint) as whole counts when the encoder has a resolution.
  bool SensedPose(Pose* X_CsC) const override;
  // Reports the camera's twist at every physics step: Log(X_k⁻¹ X_{k+1}) / h, the pose at
  // the ends of the step (the joints move at a constant q̇ over it), for h.
  bool SetMotionSink(control::MotionSink* sink) override;

  const robot::Arm& arm() const { return arm_; }
  const Pose& X_CsB() const { return X_CsB_; }
  const Eigen::VectorXd& qd_cmd() const { return qd_cmd_; }

 private:
  control::PlantFault PhysicsStep(const Vector6d& xi);
  void RefreshJacobian();
  control::PlantFault UpdatePose();
  control::PlantFault JointCommand(const Vector6d& xi);
  control::PlantFault Fault(control::PlantFault f, std::string message);
  void Account(const robot::ArmStepReport& r, double h);
  void ResetHunting();
  void ReportMotion();
  void DriveFields(std::vector<std::pair<std::string, double>>* f) const;

  std::shared_ptr<const robot::ArmModel> model_;
  RobotPlantOptions o_;
  robot::Arm arm_;
  Pose X_CsB_, X_CsC_;
  double h_ = 0.0;
  // Pieces: the time they reached, completed physics steps, ∫ξ dt over the current step.
  double t_ = 0.0;
  long steps_ = 0;
  Vector6d acc_ = Vector6d::Zero();
  // Joint law state: ᵉJ_e at the last refresh and the tick it belongs to; the last command.
  robot::Matrix6Xd J_;
  std::optional<control::JointLawFactor> law_;  // eq. 22 at J_, decomposed once per refresh
  long jacobian_tick_ = -1;
  bool jacobian_fresh_ = false;
  Vector6d last_xi_ = Vector6d::Zero();
  Eigen::VectorXd qd_cmd_;
  robot::DriveGains drive_;                // as tuned at the initial configuration
  control::MotionSink* motion_ = nullptr;  // SetMotionSink
  Pose X_reported_;                        // the camera at the last step reported
  control::PlantFault fault_ = control::PlantFault::kNone;
  std::string fault_message_;
  // Summary.
  Eigen::VectorXd tau_sq_dt_;
  StickAccount stick_;
  HuntingDetector hunting_;
  Eigen::VectorXd theta_;                 // scratch: the sensed angles
  mutable Eigen::VectorXd sensed_theta_;  // scratch of SensedPose
  double time_ = 0.0, speed_saturated_s_ = 0.0, torque_saturated_s_ = 0.0;
  double sigma_min_ = 0.0;
  bool last_speed_saturated_ = false;
};

}  // namespace pulsevs::sim
