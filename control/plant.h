#pragma once
// The plant: what carries the camera. The servo loop commands a camera twist; the plant
// turns it into the true motion of the camera C in the desired camera frame C*.
//
// Contract (one run): Reset(X_C*C0) places the camera; then Advance(ξ, τ) is called for
// consecutive pieces [t, t + τ) of the run, τ > 0, over which the commanded body twist
// ξ = (v, ω) (expressed in C, m/s and rad/s) is constant. Pieces are split at every pulse
// edge, control-tick boundary and sample instant, so a plant with its own internal step
// (a robot's physics step) must handle pieces that do not line up with it. X_CsC() is the
// true pose after the last piece.
//
// A plant may report the camera's true motion as it makes it (SetMotionSink: the arm's
// twist at every physics step, for the band RMS of control/band_rms.h), add columns to the
// per-tick trace (TraceColumns / AppendTraceValues, sampled
// at the start of every control tick) and fields to the run summary (SummaryFields, at the
// end of the run), and may end a run with a fault (a joint limit, a singularity).
#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "core/enum_names.h"
#include "core/pose.h"

namespace pulsevs::control {

// Why a plant stopped following the command; kNone while it follows.
enum class PlantFault { kNone, kJointLimit, kSingular, kNonFinite };
constexpr auto EnumNames(PlantFault) {
  return std::to_array<EnumName<PlantFault>>({{PlantFault::kNone, "none"},
                                              {PlantFault::kJointLimit, "joint_limit"},
                                              {PlantFault::kSingular, "singular"},
                                              {PlantFault::kNonFinite, "non_finite"}});
}

// Receives a plant's true camera motion: consecutive intervals of dt seconds over which the
// camera's body twist (v, ω in C, m/s and rad/s) is constant, in time order.
class MotionSink {
 public:
  virtual ~MotionSink() = default;
  virtual void OnMotion(const Eigen::Vector3d& v, const Eigen::Vector3d& w, double dt) = 0;
};

class Plant {
 public:
  virtual ~Plant() = default;

  // Starts a run with the camera at X_C*C0.
  virtual void Reset(const Pose& X_CsC0) = 0;
  // Moves under the body twist (v, w) in C, constant for tau seconds. Returns kNone, or the
  // fault that ends the run (the pose then stays where the fault occurred).
  virtual PlantFault Advance(const Eigen::Vector3d& v, const Eigen::Vector3d& w, double tau) = 0;
  // The true pose of the camera in the desired camera frame.
  virtual const Pose& X_CsC() const = 0;

  // From the next Reset or Advance on, reports the true motion to `sink` (null: stops).
  // Returns false for a plant that does not report it: the loop then takes each piece's
  // motion as the constant twist Log(X_before⁻¹ X_after)/τ, exact for a plant whose pose is
  // current after every piece and moves at a constant twist over it. (The free-flying
  // camera moves by each piece's commanded twist exactly: the loop takes those.)
  virtual bool SetMotionSink(MotionSink* /*sink*/) { return false; }

  // Extra trace columns (names) and their values at the current instant, in that order.
  virtual std::vector<std::string> TraceColumns() const { return {}; }
  virtual void AppendTraceValues(std::vector<double>* /*values*/) const {}
  // Extra summary fields of the run so far (name, value).
  virtual std::vector<std::pair<std::string, double>> SummaryFields() const { return {}; }
  // Where the plant's own sensors put the camera now (the arm: forward kinematics of its
  // encoder readings), for a filter that predicts from the sensed motion; false: no sensing.
  virtual bool SensedPose(Pose* /*X_CsC*/) const { return false; }
  // A one-line description of the fault returned by Advance (empty if none).
  virtual std::string FaultMessage() const { return {}; }
};

// The free-flying camera of the paper: the pose is integrated exactly on SE(3), each piece
// being the closed-form exponential of its constant body twist,
//     X_C*C ← X_C*C · Exp(v, ω, τ).
// Exponentials of recently seen (v, ω, τ) are reused bit for bit (within a vision period
// the command is held and only a few distinct pieces repeat).
class FreeFlyingCamera final : public Plant {
 public:
  void Reset(const Pose& X_CsC0) override;
  PlantFault Advance(const Eigen::Vector3d& v, const Eigen::Vector3d& w, double tau) override;
  const Pose& X_CsC() const override { return X_; }
  // Exact sensing: the free-flying camera knows where it is.
  bool SensedPose(Pose* X_CsC) const override {
    *X_CsC = X_;
    return true;
  }

 private:
  struct Cached {
    Eigen::Vector3d v, w;
    double tau = -1.0;
    Pose E;
  };
  static constexpr int kCacheSize = 8;
  Pose X_;
  Cached cache_[kCacheSize];
  int next_ = 0;
};

}  // namespace pulsevs::control
