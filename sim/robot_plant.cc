#include "sim/robot_plant.h"

#include <cmath>
#include <cstdio>

#include "core/error.h"

namespace pulsevs::sim {

using control::PlantFault;

std::string RobotPlantOptions::Validate() const {
  if (!(ts > 0.0)) return "robot plant: ts must be > 0";
  if (!(singular_sigma >= 0.0)) return "robot plant: singular_sigma must be >= 0";
  if (!(stuck_speed > 0.0)) return "robot plant: stuck_speed must be > 0";
  if (!(hunting_window > 0.0)) return "robot plant: hunting_window must be > 0";
  std::string p = arm.Validate();
  if (p.empty()) p = law.Validate();
  if (p.empty()) p = ik.Validate();
  return p;
}

Pose DefaultBasePlacement(const Pose& X_BE_home, const Pose& X_EC, const Pose& X_CsC0) {
  const Pose X_CsE_goal = X_EC.inverse();
  const Pose X_CsE0 = X_CsC0 * X_EC.inverse();
  const Eigen::Matrix3d R = X_CsE_goal.rotation() * X_BE_home.rotation().transpose();
  const Eigen::Vector3d mid = 0.5 * (X_CsE0.translation() + X_CsE_goal.translation());
  return Pose(R, mid - R * X_BE_home.translation());
}

namespace {

// The arm's options with speedj's cycle at the control tick (one set-point a tick).
robot::ArmOptions ArmOptionsOf(const RobotPlantOptions& o) {
  robot::ArmOptions a = o.arm;
  a.speedj.cycle = o.ts;
  return a;
}

}  // namespace

void StickAccount::Reset(int n) {
  stuck_s.setZero(n);
  stick_slip.setZero(n);
  was_stuck.setConstant(n, false);
  any_stuck_s = slow_s = 0.0;
}

void StickAccount::Add(const Eigen::Array<bool, Eigen::Dynamic, 1>& stuck,
                       const Eigen::VectorXd& qd, const Eigen::VectorXd& qd_cmd, double threshold,
                       double h) {
  bool any = false, slow = false;
  for (int i = 0; i < qd_cmd.size(); ++i) {
    if (!(std::abs(qd_cmd[i]) > threshold)) continue;
    slow = slow || std::abs(qd[i]) < threshold;
    if (stuck[i]) {
      stuck_s[i] += h;
      any = true;
    } else if (was_stuck[i]) {
      ++stick_slip[i];
    }
  }
  if (any) any_stuck_s += h;
  if (slow) slow_s += h;
  was_stuck = stuck;
}

void HuntingDetector::Reset(const Eigen::VectorXd& quanta, double window_s,
                            const Eigen::VectorXd& theta0) {
  const int n = static_cast<int>(quanta.size());
  quantum = quanta;
  window = window_s;
  reversals.assign(n, {});
  slips.assign(n, {});
  count.assign(n, 0);
  direction.assign(n, 0);
  was_stuck.setConstant(n, false);
  for (int i = 0; i < n; ++i) {
    if (quantum[i] > 0.0) count[i] = static_cast<long long>(std::floor(theta0[i] / quantum[i]));
  }
}

void HuntingDetector::Add(double t, const Eigen::VectorXd& theta,
                          const Eigen::Array<bool, Eigen::Dynamic, 1>& stuck,
                          const Eigen::VectorXd& qd_cmd, double threshold) {
  for (int i = 0; i < quantum.size(); ++i) {
    if (!(quantum[i] > 0.0)) continue;
    const long long c = static_cast<long long>(std::floor(theta[i] / quantum[i]));
    if (c != count[i]) {
      const int d = c > count[i] ? 1 : -1;
      if (direction[i] != 0 && d != direction[i]) reversals[i].emplace_back(t, count[i]);
      direction[i] = d;
      count[i] = c;
    }
    if (!stuck[i] && was_stuck[i] && std::abs(qd_cmd[i]) > threshold) slips[i].push_back(t);
    while (!reversals[i].empty() && reversals[i].front().first < t - window) {
      reversals[i].pop_front();
    }
    while (!slips[i].empty() && slips[i].front() < t - window) slips[i].pop_front();
  }
  was_stuck = stuck;
}

void HuntingDetector::Fields(double t_end, std::vector<std::pair<std::string, double>>* f) const {
  if (!Active()) return;
  std::vector<std::pair<std::string, double>> joints;
  int hunting = 0;
  for (int i = 0; i < quantum.size(); ++i) {
    if (!(quantum[i] > 0.0)) continue;
    const auto& r = reversals[i];
    long long swing = 0;
    for (std::size_t k = 1; k < r.size(); ++k) {
      swing = std::max(swing, std::abs(r[k].second - r[k - 1].second));
    }
    const double period =
        r.size() >= 3 ? 2.0 * (r.back().first - r.front().first) / (r.size() - 1.0) : 0.0;
    if (static_cast<int>(r.size()) >= kHuntingReversals) ++hunting;
    std::string tail = "_";
    tail += std::to_string(i + 1);
    joints.emplace_back("robot_hunting_reversals" + tail, static_cast<double>(r.size()));
    joints.emplace_back("robot_hunting_amplitude_counts" + tail, static_cast<double>(swing));
    joints.emplace_back("robot_hunting_period_s" + tail, period);
    joints.emplace_back("robot_hunting_stick_slip" + tail, static_cast<double>(slips[i].size()));
  }
  f->emplace_back("robot_hunting", hunting > 0 ? 1.0 : 0.0);
  f->emplace_back("robot_hunting_joints", static_cast<double>(hunting));
  f->emplace_back("robot_hunting_window_s", t_end > window * (1.0 - 1e-9) ? window : t_end);
  f->insert(f->end(), joints.begin(), joints.end());
}

RobotPlant::RobotPlant(std::shared_ptr<const robot::ArmModel> model,
                       const RobotPlantOptions& options)
    : model_(std::move(model)), o_(options), arm_(model_, ArmOptionsOf(options), model_->home()) {
  const std::string p = o_.Validate();
  if (!p.empty()) throw InputError(p);
  if (o_.law.max_speed.size() == 0) o_.law.max_speed = model_->max_speed();
  h_ = model_->physics_step();
  const int n = model_->dof();
  J_.resize(6, n);
  qd_cmd_.setZero(n);
  tau_sq_dt_.setZero(n);
  stick_.Reset(n);
}

void RobotPlant::Reset(const Pose& X_CsC0) {
  X_CsB_ =
      o_.X_CsB ? *o_.X_CsB : DefaultBasePlacement(model_->X_BE(model_->home()), o_.X_EC, X_CsC0);
  const Pose X_BE0 = X_CsB_.inverse() * X_CsC0 * o_.X_EC.inverse();
  const robot::IkResult ik = robot::SolveIk(model_->chain(), X_BE0, model_->home(), o_.ik);
  if (!ik.converged) {
    const std::string base = o_.X_CsB ? "robot.base" : "the default robot.base";
    throw InputError((o_.source.empty() ? "" : o_.source + ": ") + "initial pose with " + base +
                     ": out of reach of the " + model_->name() + " (inverse kinematics: " +
                     ik.message + "); move the base (robot.base) or the start (initial)");
  }
  arm_.Reset(ik.q);
  X_CsC_ = X_CsB_ * arm_.X_BE() * o_.X_EC;
  X_reported_ = X_CsC_;
  drive_ = model_->DriveGainsAt(ik.q);
  t_ = 0.0;
  steps_ = 0;
  acc_.setZero();
  jacobian_tick_ = -1;
  jacobian_fresh_ = false;
  last_xi_.setZero();
  qd_cmd_.setZero();
  fault_ = PlantFault::kNone;
  fault_message_.clear();
  tau_sq_dt_.setZero();
  time_ = speed_saturated_s_ = torque_saturated_s_ = 0.0;
  stick_.Reset(model_->dof());
  ResetHunting();
  sigma_min_ = std::numeric_limits<double>::infinity();
  last_speed_saturated_ = false;
}

PlantFault RobotPlant::Advance(const Eigen::Vector3d& v, const Eigen::Vector3d& w, double tau) {
  if (fault_ != PlantFault::kNone) return fault_;
  Vector6d xi;
  xi << v, w;
  const double t1 = t_ + tau;
  const double tol = 1e-9 * h_;
  double t0 = t_;
  const long steps0 = steps_;
  // Every physics step the pieces complete (to round-off) runs on the mean twist over it.
  for (double b = (steps_ + 1) * h_; b <= t1 + tol; b = (steps_ + 1) * h_) {
    acc_ += xi * std::max(0.0, b - t0);
    t0 = b;
    const PlantFault f = PhysicsStep(acc_ / h_);
    acc_.setZero();
    ++steps_;
    if (f != PlantFault::kNone) return f;
    if (motion_ != nullptr) ReportMotion();
  }
  acc_ += xi * std::max(0.0, t1 - t0);
  t_ = t1;
  return steps_ > steps0 ? UpdatePose() : PlantFault::kNone;
}

bool RobotPlant::SetMotionSink(control::MotionSink* sink) {
  motion_ = sink;
  return true;
}

void RobotPlant::ReportMotion() {
  const Pose X = X_CsB_ * arm_.X_BE() * o_.X_EC;
  const Vector6d xi = (X_reported_.inverse() * X).Log() / h_;
  motion_->OnMotion(xi.head<3>(), xi.tail<3>(), h_);
  X_reported_ = X;
}

void RobotPlant::RefreshJacobian() {
  Pose X_BE;
  arm_.JacobianE(&J_, &X_BE);
  law_.emplace(o_.X_EC, J_, o_.law);
  jacobian_fresh_ = true;
}

// Eq. 22 for the step's mean twist, with the Jacobian of the current refresh.
PlantFault RobotPlant::JointCommand(const Vector6d& xi) {
  const bool tick = o_.jacobian_refresh == JacobianRefresh::kTick;
  const long tick_index = static_cast<long>(std::floor(steps_ * h_ / o_.ts + 1e-9));
  if (!tick || tick_index != jacobian_tick_) {
    RefreshJacobian();
    jacobian_tick_ = tick_index;
  }
  // The joint law is a function of (ξ, J) only: reuse the last command when neither changed.
  if (jacobian_fresh_ || xi != last_xi_) {
    const control::JointLawResult law = law_->Apply(xi);
    qd_cmd_ = law.qd;
    last_xi_ = xi;
    last_speed_saturated_ = law.saturated;
    jacobian_fresh_ = false;
    sigma_min_ = std::min(sigma_min_, law.sigma_min);
    if (law.sigma_min < o_.singular_sigma) {
      char buf[160];
      std::snprintf(buf, sizeof(buf),
                    "robot %s: singular configuration at t = %.6g s: sigma_min(cV_e eJ_e) = %.3g "
                    "< %.3g",
                    model_->name().c_str(), steps_ * h_, law.sigma_min, o_.singular_sigma);
      return Fault(PlantFault::kSingular, buf);
    }
  }
  return PlantFault::kNone;
}

PlantFault RobotPlant::Fault(PlantFault f, std::string message) {
  fault_ = f;
  fault_message_ = std::move(message);
  return f;
}

PlantFault RobotPlant::PhysicsStep(const Vector6d& xi) {
  if (!xi.allFinite()) return Fault(PlantFault::kNonFinite, "robot: non-finite camera twist");
  const PlantFault law = JointCommand(xi);
  if (law != PlantFault::kNone) return law;
  const robot::ArmStepReport& r = arm_.Step(qd_cmd_, h_);
  Account(r, h_);
  if (r.fault == robot::ArmFault::kJointLimit) {
    const int j = r.fault_joint;
    const robot::DhJoint& dh = model_->chain().joints()[j];
    const bool upper = r.q[j] >= dh.upper;
    char buf[200];
    std::snprintf(buf, sizeof(buf),
                  "robot %s: joint %d (%s) reached its %s limit %.6g at t = %.6g s",
                  model_->name().c_str(), j + 1, model_->joints()[j].name.c_str(),
                  upper ? "upper" : "lower", upper ? dh.upper : dh.lower, time_);
    X_CsC_ = X_CsB_ * arm_.X_BE() * o_.X_EC;
    return Fault(PlantFault::kJointLimit, buf);
  }
  if (r.fault == robot::ArmFault::kNonFinite) {
    return Fault(PlantFault::kNonFinite, "robot " + model_->name() + ": non-finite joint state");
  }
  return PlantFault::kNone;
}

// The camera pose at the current joints (once per Advance: the steps in between need none).
PlantFault RobotPlant::UpdatePose() {
  const Pose X = X_CsB_ * arm_.X_BE() * o_.X_EC;
  if (!X.translation().allFinite() || !X.rotation().allFinite()) {
    return Fault(PlantFault::kNonFinite, "robot " + model_->name() + ": non-finite camera pose");
  }
  X_CsC_ = X;
  return PlantFault::kNone;
}

void RobotPlant::Account(const robot::ArmStepReport& r, double h) {
  time_ += h;
  tau_sq_dt_ += r.tau_squared_dt;
  if (last_speed_saturated_) speed_saturated_s_ += h;
  if (r.saturated.any()) torque_saturated_s_ += h;
  stick_.Add(r.stuck, r.qd, qd_cmd_, o_.stuck_speed, h);
  if (hunting_.Active()) {
    arm_.SensedAngles(&theta_);
    hunting_.Add(time_, theta_, r.stuck, qd_cmd_, o_.stuck_speed);
  }
}

// The hunting detector on the encoders' quanta (in the loop or not) and the start's angles.
void RobotPlant::ResetHunting() {
  const int n = model_->dof();
  Eigen::VectorXd quanta(n);
  for (int i = 0; i < n; ++i) quanta[i] = o_.arm.encoder.Quantum(model_->joints()[i].dh.type);
  arm_.SensedAngles(&theta_);
  hunting_.Reset(quanta, o_.hunting_window, theta_);
}

bool RobotPlant::SensedPose(Pose* X_CsC) const {
  arm_.SensedAngles(&sensed_theta_);
  for (int i = 0; i < sensed_theta_.size(); ++i) {
    const double quantum = o_.arm.encoder.Quantum(model_->joints()[i].dh.type);
    if (quantum > 0.0) sensed_theta_[i] = robot::QuantizeAngle(sensed_theta_[i], quantum);
  }
  *X_CsC = X_CsB_ * model_->chain().Fk(sensed_theta_) * o_.X_EC;
  return true;
}

std::vector<std::string> RobotPlant::TraceColumns() const {
  return RobotTraceColumns(model_->dof());
}

std::vector<std::string> RobotTraceColumns(int n) {
  std::vector<std::string> c;
  for (const char* prefix : {"q_", "qd_", "qd_cmd_", "tau_"}) {
    for (int i = 1; i <= n; ++i) c.push_back(prefix + std::to_string(i));
  }
  return c;
}

void RobotPlant::AppendTraceValues(std::vector<double>* values) const {
  const robot::ArmStepReport& r = arm_.last_report();
  for (const Eigen::VectorXd* x : {&arm_.q(), &arm_.qd(), &qd_cmd_, &r.tau}) {
    for (int i = 0; i < x->size(); ++i) values->push_back((*x)[i]);
  }
}

std::vector<std::pair<std::string, double>> RobotPlant::SummaryFields() const {
  const int n = model_->dof();
  const double T = std::max(time_, 1e-300);
  std::vector<std::pair<std::string, double>> f;
  f.emplace_back("robot_tau_rms", std::sqrt(tau_sq_dt_.sum() / (n * T)));
  f.emplace_back("robot_tau_squared_dt", tau_sq_dt_.sum());
  for (int i = 0; i < n; ++i) {
    f.emplace_back("robot_tau_rms_" + std::to_string(i + 1), std::sqrt(tau_sq_dt_[i] / T));
  }
  f.emplace_back("robot_time_stuck_s", stick_.any_stuck_s);
  for (int i = 0; i < n; ++i) {
    f.emplace_back("robot_time_stuck_s_" + std::to_string(i + 1), stick_.stuck_s[i]);
  }
  f.emplace_back("robot_stick_slip_events", static_cast<double>(stick_.stick_slip.sum()));
  for (int i = 0; i < n; ++i) {
    f.emplace_back("robot_stick_slip_events_" + std::to_string(i + 1),
                   static_cast<double>(stick_.stick_slip[i]));
  }
  f.emplace_back("robot_time_slow_s", stick_.slow_s);
  f.emplace_back("robot_speed_saturated_s", speed_saturated_s_);
  f.emplace_back("robot_torque_saturated_s", torque_saturated_s_);
  f.emplace_back("robot_torque_saturated_fraction", time_ > 0.0 ? torque_saturated_s_ / T : 0.0);
  f.emplace_back("robot_sigma_min", std::isfinite(sigma_min_) ? sigma_min_ : 0.0);
  f.emplace_back("robot_physics_steps", static_cast<double>(steps_));
  DriveFields(&f);
  hunting_.Fields(time_, &f);
  return f;
}

// The PI drives as tuned at the initial configuration (robot_plant.h).
void RobotPlant::DriveFields(std::vector<std::pair<std::string, double>>* f) const {
  if (o_.arm.drive != robot::DriveMode::kPi || drive_.inertia.size() == 0) return;
  const std::vector<robot::JointSpec>& joints = model_->joints();
  const int n = static_cast<int>(joints.size());
  bool same = true;
  for (const robot::JointSpec& j : joints) {
    same = same && j.drive.bandwidth_hz == joints[0].drive.bandwidth_hz &&
           j.drive.damping_ratio == joints[0].drive.damping_ratio;
  }
  for (int i = 0; i < (same ? 1 : n); ++i) {
    std::string tail;
    if (!same) {
      tail = "_";
      tail += std::to_string(i + 1);
    }
    f->emplace_back("robot_drive_bandwidth_hz" + tail, joints[i].drive.bandwidth_hz);
    f->emplace_back("robot_drive_natural_hz" + tail, joints[i].drive.natural_hz());
  }
  for (int i = 0; i < n; ++i) {
    std::string key = "robot_drive_inertia_";
    key += std::to_string(i + 1);
    f->emplace_back(key, drive_.inertia[i]);
  }
}

}  // namespace pulsevs::sim
