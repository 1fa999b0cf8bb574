#pragma once
// A multirate error-state Kalman filter on SE(3) for the camera pose X = X_C*C: predicted at
// the control rate from the camera's known motion, corrected at the vision rate with each
// frame's pose and covariance, measurements possibly delayed (latency, mid-exposure stamps).
//
// Error and its covariance: the right (body, frame C) perturbation,
//     X = X̂ · Exp(ε),   ε = (ρ, φ) ∈ R⁶ (m, rad; Pose::Exp's order),   P = E[ε εᵀ].
// Motion: the camera moves by known relative poses Δ (body frame, X(t₁) = X(t₀) · Δ), each
// over a piece of constant twist, plus a random walk w of spectral density
// Q = diag(q_v² I, q_w² I) in C (ProcessNoise):
//     X̂ ← X̂ · Δ,   ε ← Ad(Δ⁻¹) ε + w,   P ← Ad(Δ⁻¹) P Ad(Δ⁻¹)ᵀ + Q·τ.
// With a known body-frame input the error's dynamics do not depend on the state (the
// invariant EKF's property, Barrau and Bonnabel 2017): the propagation is exact. The
// isotropic Q is taken as invariant under the motion (exact for the rotation; it leaves out
// the coupling q_w² [p]× of a piece's translation p, second order for a piece's length).
// Measurement: Y = X · Exp(ν), ν ~ N(0, R) in C; innovation z = Log(X̂⁻¹ Y), H = I:
//     S = P + R,  d² = zᵀ S⁻¹ z (gated above gate_chi2),  K = P S⁻¹,
//     X̂ ← X̂ · Exp(K z),  P ← (I − K) P (I − K)ᵀ + K R Kᵀ (Joseph form).
//
// Delays: the filter keeps its anchor, the posterior (t_a, X̂_a, P_a) at the capture instant of
// the last correction, and the pieces of motion since. A measurement captured at t_c ≥ t_a is
// applied there, the prior at t_c being the anchor moved by the pieces in between (a piece cut
// at t_c moves by its constant twist over its part), and becomes the new anchor; the current
// estimate is the anchor moved to the last piece. Measurements come in the order they were
// captured, so this is the filter that would have run had each arrived at its capture, at no
// re-prediction cost. One captured before the anchor (out of order) is refused (kTooOld).
// Pieces older than history_s are folded into the anchor, which bounds the memory; the first
// valid measurement initialises the filter (X̂ = Y, P = R at its capture instant), and so
// does the last of reinit_after_gated outliers in a row.
#include <Eigen/Core>
#include <cstdint>
#include <deque>
#include <string>

#include "core/enum_names.h"
#include "core/pose.h"
#include "core/settings.h"

namespace pulsevs::vision {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

// Where the filter's motion comes from: the twist the controller commanded, or the plant's
// own sensing of the camera (the arm: forward kinematics of its encoder readings).
enum class FilterMotion { kCommanded, kSensed };
constexpr auto EnumNames(FilterMotion) {
  return std::to_array<EnumName<FilterMotion>>(
      {{FilterMotion::kCommanded, "commanded"}, {FilterMotion::kSensed, "sensed"}});
}

struct PoseFilterOptions {
  double process_noise_v = 0.0;  // q_v, m/√s: the translation's random walk (0: exact motion)
  double process_noise_w = 0.0;  // q_w, rad/√s: the rotation's
  // Innovations with d² above this are outliers, not applied: χ²(6)'s 99.9 % quantile.
  double gate_chi2 = 22.457744484825326;
  double history_s = 1.0;  // pieces kept for delayed measurements, s
  FilterMotion motion = FilterMotion::kCommanded;
  // This many outliers in a row re-initialise the filter from the last (a motion model that
  // has drifted would otherwise refuse every frame for good); 0: never.
  int reinit_after_gated = 10;

  std::string Validate() const;
  template <class Archive>
  void Serialize(Archive* a) {
    using settings::Setting;
    a->Visit(Setting("motion", &motion)
                 .Doc("what the filter predicts from: the twist the controller commanded, or the "
                      "plant's sensing of the camera (the arm: forward kinematics of its encoder "
                      "readings; the free-flying camera: its exact pose)"));
    a->Visit(Setting("process_noise_v", &process_noise_v)
                 .Min(0)
                 .Max(10)
                 .Unit("m/sqrt(s)")
                 .Doc("translation random walk of the motion model, per axis of C; 0: the motion "
                      "is known exactly"));
    a->Visit(Setting("process_noise_w", &process_noise_w)
                 .Min(0)
                 .Max(10)
                 .Unit("rad/sqrt(s)")
                 .Doc("rotation random walk of the motion model, per axis of C"));
    a->Visit(Setting("gate_chi2", &gate_chi2)
                 .Above(0)
                 .Doc("innovations whose squared Mahalanobis distance exceeds this are outliers "
                      "(counted, not applied); default chi-square(6) at 99.9 %"));
    a->Visit(Setting("reinit_after_gated", &reinit_after_gated)
                 .Min(0)
                 .Max(1000000)
                 .Unit("frames")
                 .Doc("this many outliers in a row re-initialise the filter from the last one "
                      "(filter_reinitialised); 0: never"));
    a->Visit(Setting("history_s", &history_s)
                 .Above(0)
                 .Max(60)
                 .Unit("s")
                 .Doc("motion kept for delayed measurements; older captures are refused"));
  }
};

// What a measurement did to the filter.
enum class FilterOutcome { kInitialised, kCorrected, kGated, kTooOld, kNoMeasurement };
constexpr auto EnumNames(FilterOutcome) {
  return std::to_array<EnumName<FilterOutcome>>({{FilterOutcome::kInitialised, "initialised"},
                                                 {FilterOutcome::kCorrected, "corrected"},
                                                 {FilterOutcome::kGated, "gated"},
                                                 {FilterOutcome::kTooOld, "too_old"},
                                                 {FilterOutcome::kNoMeasurement, "predicted"}});
}

// The filter at a measurement's capture instant t: the posterior (corrected, initialised) or
// the prior (gated, no measurement); `valid` false before the filter has an estimate.
struct FilterStep {
  FilterOutcome outcome = FilterOutcome::kNoMeasurement;
  bool valid = false;
  double t = 0.0;
  Pose X;
  Matrix6d P = Matrix6d::Zero();
  double mahalanobis2 = 0.0;  // d² of the innovation (corrected, gated)
};

class PoseFilter {
 public:
  // Throws InputError on invalid options.
  explicit PoseFilter(const PoseFilterOptions& options = {});

  void Reset();
  // The camera moved by Δ (body frame) over the piece (t_now, t] of constant twist, t > t_now.
  void Predict(double t, const Pose& delta);
  // A measurement Y of X captured at t_c ≤ t_now, covariance R (body frame, symmetric
  // positive definite).
  FilterStep Correct(double t_c, const Pose& Y, const Matrix6d& R);
  // The filter at t_c without a measurement (a frame that gave none).
  FilterStep PriorAt(double t_c) const;

  bool initialised() const { return initialised_; }
  double t() const { return t_now_; }
  const Pose& X() const { return X_now_; }  // at t()
  Matrix6d P() const;                       // at t()
  int corrections() const { return corrections_; }
  int gated() const { return gated_; }
  int too_old() const { return too_old_; }
  int reinitialised() const { return reinitialised_; }
  const PoseFilterOptions& options() const { return o_; }

 private:
  struct Piece {
    double t0, t1;
    Pose delta;
  };
  // The motion from t0 to t1, t_a ≤ t0 ≤ t1 ≤ t_now (from the start of the log if
  // uninitialised).
  Pose MotionBetween(double t0, double t1) const;
  Matrix6d Propagated(const Matrix6d& P, const Pose& delta, double dt) const;
  void Fold();
  void DropPiecesBefore(double t);

  PoseFilterOptions o_;
  Eigen::Matrix<double, 6, 1> q_;  // Q's diagonal, per second
  bool initialised_ = false;
  double t_a_ = 0.0, t_now_ = 0.0;
  Pose X_a_, X_now_;
  Matrix6d P_a_ = Matrix6d::Zero();
  std::deque<Piece> log_;
  int corrections_ = 0, gated_ = 0, too_old_ = 0, reinitialised_ = 0, gated_in_row_ = 0;
  FilterStep Initialise(double t_c, const Pose& Y, const Matrix6d& R);
};

// Ad(X), the adjoint on twists (v, ω): X · Exp(ξ) = Exp(Ad(X) ξ) · X.
Matrix6d Adjoint(const Pose& X);
// The estimate X_CT's error δ = (δp, δθ) (pose_estimator.h) as the body-frame error of
// X_C*C = X_C*T · X_CT⁻¹: ε = −A δ, A = [[I, [p_CT]×], [0, I]] (returned: A; A⁻¹ = 2I − A).
Matrix6d CsCErrorJacobian(const Pose& X_CT);
// The body-frame covariance of X_C*C from the covariance of δ: A Σ Aᵀ.
Matrix6d CsCCovarianceFromEstimate(const Pose& X_CT, const Matrix6d& cov_delta);
// The covariance of X in the (δt, δθ) of its translation and left rotation in the parent
// frame (t = t̂ + δt, R = exp([δθ]×) R̂, the pose columns' order), from a body-frame one:
// diag(R̂, R̂) P diag(R̂, R̂)ᵀ.
Matrix6d ParentFrameCovariance(const Pose& X, const Matrix6d& P_body);
// εᵀ P⁻¹ ε with ε = Log(X̂⁻¹ X_true) (body frame): the normalized estimation error squared.
double Nees(const Pose& X_est, const Matrix6d& P, const Pose& X_true);

}  // namespace pulsevs::vision
