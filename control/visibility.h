#pragma once
// Keeping the target in view: the image-boundary constraint the paper leaves as further work
// (its conclusion: "controlling independently translational and rotational camera motions").
//
// Frames and features: the camera C, the desired camera C*, the feature points P_j given in
// C*; from the estimate X_C*C each is seen at p_C = R_C*Cᵀ (P_j − t), in the normalized image
// plane at s_j = (x, y) = (X/Z, Y/Z), moving under the camera's body twist ξ = (v, ω) (in C)
// as ṡ_j = L_j ξ with the point interaction matrix
//     L_j = [ −1/Z   0    x/Z   xy      −(1+x²)   y ]
//           [  0    −1/Z  y/Z   1+y²    −xy      −x ].
// The window W is the image less a margin (pixels, in the normalized plane through the
// intrinsics). A feature is a point or a disc of radius r_j (m): its image is taken as the
// circle of radius ρ_j = r_j/Z about s_j (the fronto-parallel size, the semi-major axis of a
// tilted disc's ellipse), so that the margin is kept by the feature's outline. Its signed
// distances to W's four sides are b = x − x_min − ρ, x_max − x − ρ, y − y_min − ρ,
// y_max − y − ρ (normalized units; < 0 outside), and ḃ = ±L_jc ξ + (r_j/Z²) Ż with
// Ż = [0 0 −1 −Zy Zx 0] ξ.
//
// Where the constraint acts: on the *unmodulated* command. The decoupled law gives the unit
// command u = (v̂, ω̂) (pbvs.h) and the channels' mean gains ḡ = (λ d_v, λ d_ω) (the gain
// tuning's), so the mean twist over a vision period is ξ̄ = (ḡ_v v̂, ḡ_ω ω̂) for every mode.
// A strategy turns ξ̄ into a constrained mean twist ξ̄' and returns u' = (ξ̄'_v / ḡ_v,
// ξ̄'_ω / ḡ_ω); PWM and PFM then modulate u' exactly as they modulate u: the pulses keep their
// shape and timing, and each period's mean motion is the constrained gain-tuning motion. The
// ripple inside a period (PWM's Δ is ~2e-3 in the normalized plane, ~2 px here) is what the
// margin must also cover. The gain tuning's equal convergence time holds only while the
// constraint is inactive: an active constraint changes one or both channels' progress, so
// the errors no longer reach e_N together (RunResult's per-channel convergence times).
//
// Strategies (Visibility):
//  - kSwitched (the paper's proposal, in the spirit of Chesi et al., T-RO 2004): translation
//    and rotation controlled independently, switched on a look-ahead. While the decoupled
//    motion from the current estimate stays in W all the way to the goal (its closed form with
//    the mean gains: t(τ) = t e^{−ḡ_v τ}, θu(τ) = θu e^{−ḡ_ω τ}, checked at kLookaheadSamples
//    instants over 5 time constants of the slower channel), the command is the decoupled one.
//    Otherwise the translation keeps its decoupled command and the rotation about the optical
//    axis its own, while the rotation about x and y keeps the features' centroid s̄ on its goal
//    value: L̄_ωxy (ω_x, ω_y) = −λ (s̄ − s̄*) − L̄_v v − L̄_ωz ω_z (L̄ the mean of the L_j; the
//    translation's image motion fed forward). It switches back once the decoupled motion's
//    path keeps half the zone clear of W's sides (hysteresis).
//  - kHybrid (Kermorgant & Chaumette, IROS 2011): the pose features and the image points
//    stacked, ξ̄' = argmin ‖D (L_3D ξ + Ḡ e)‖² + Σ_j,c h_jc² (L_jc ξ + λ (s_jc − s*_jc))², with
//    e = (t, θu), L_3D = diag(R_C*C, L_θu), D = diag(I/Z̄, I) (m/s to the normalized plane's
//    units, Z̄ the points' mean depth), s* the goal image points and a weight per coordinate
//    h = (z − b)/b for 0 < b < z (zero in the safe zone, growing without bound at W's side;
//    capped at kMaxHybridWeight, which it takes outside W; a point behind the camera has no
//    image and no row). With every weight zero
//    ξ̄' = ξ̄ exactly.
//  - kBarrier (a control barrier function, minimally invasive): the closest mean twist to ξ̄
//    in the metric D that keeps every feature's distances from falling faster than their own
//    decay, ḃ ≥ −γ b for each feature and side (ḃ = ±L_j ξ),
//        ξ̄' = argmin ‖D (ξ − ξ̄)‖²   s.t.  ±L_jc ξ ≥ −γ b_jc,
//    a small QP solved exactly (ProjectOntoPolyhedron). Infeasible (possible only from outside
//    W): the least-squares compromise, counted.
// Every strategy leaves the command as it is while no feature is within reach of W (kNone
// always).
#include <Eigen/Core>
#include <string>
#include <vector>

#include "control/pbvs.h"
#include "core/camera.h"
#include "core/enum_names.h"
#include "core/pose.h"
#include "core/settings.h"

namespace pulsevs::control {

enum class Visibility { kNone, kSwitched, kHybrid, kBarrier };
constexpr auto EnumNames(Visibility) {
  return std::to_array<EnumName<Visibility>>({{Visibility::kNone, "none"},
                                              {Visibility::kSwitched, "switched"},
                                              {Visibility::kHybrid, "hybrid"},
                                              {Visibility::kBarrier, "barrier"}});
}

inline constexpr int kLookaheadSamples = 48;
inline constexpr double kMaxHybridWeight = 1e3;

// The normalized-plane rectangle the features must stay in: the image [−½, W − ½] ×
// [−½, H − ½] (pixel centres at integers) less `margin_px` on each side, through the pinhole
// intrinsics (a lens camera's distortion is not applied: its window is the pinhole one).
struct ImageWindow {
  double x_min = -1.0, x_max = 1.0, y_min = -1.0, y_max = 1.0;
  static ImageWindow Of(const PinholeCamera& camera, double margin_px);
  // The four signed distances (normalized) of s to the sides, and their least.
  double Clearance(const Eigen::Vector2d& s) const;
};

// The least distance (px) of image point uv to the image border (< 0 outside).
double BorderDistancePx(const PinholeCamera& camera, const Eigen::Vector2d& uv);
// The least distance (px) to the image border of the outline of a feature of radius r_m
// (0: a point) at p_C (in C): BorderDistancePx of its image less its image radius r f/Z
// (f the larger focal length); kBehindCameraPx when Z ≤ 0 (and no less than it near the
// focal plane).
inline constexpr double kBehindCameraPx = -1e6;
double FeatureBorderDistancePx(const PinholeCamera& camera, const Eigen::Vector3d& p_C, double r_m);

struct VisibilityOptions {
  Visibility strategy = Visibility::kNone;
  double margin_px = 30.0;  // W: the image less this on every side
  double zone_px = 60.0;  // the band inside W where hybrid weights grow (and switched's hysteresis)
  double rate = 5.0;      // γ of the barrier (1/s)
  // The camera whose image bounds the features (sim resolves it): "" the vision section's,
  // or default-640x480 without one.
  std::string camera;

  std::string Validate() const;
  // The rules that need the camera and the vision period: a window left by the margin
  // (2 margin < the image's smaller side), γ T̄ ≤ 1. "" or the problem, *key (if given) the
  // setting it is about ("visibility_margin_px", "visibility_rate").
  std::string ValidateFor(const PinholeCamera& camera, double tbar,
                          std::string* key = nullptr) const;

  template <class Archive>
  void Serialize(Archive* a) {
    using settings::Setting;
    a->Visit(Setting("visibility", &strategy)
                 .Doc("keep the features in the image: none (the paper), switched (translation "
                      "and rotation independently), hybrid (weighted image points), barrier "
                      "(a control barrier function QP)"));
    a->Visit(Setting("visibility_margin_px", &margin_px)
                 .Min(0)
                 .Max(1000)
                 .Unit("px")
                 .Doc("the features' outlines (a disc's image radius included) keep this far "
                      "from the image border"));
    a->Visit(Setting("visibility_zone_px", &zone_px)
                 .Above(0)
                 .Max(1000)
                 .Unit("px")
                 .Doc("hybrid: the band inside the margin where the image points' weights grow; "
                      "switched: twice its hysteresis"));
    a->Visit(Setting("visibility_rate", &rate)
                 .Above(0)
                 .Max(1e4)
                 .Unit("1/s")
                 .Doc("barrier: γ, the fastest relative rate at which a feature may near the "
                      "margin (ḃ ≥ −γ b); at most 1/tbar (the command is held a period)"));
    a->Visit(Setting("visibility_camera", &camera)
                 .Doc("the camera whose image bounds the features: a name under assets/cameras or "
                      "a YAML path; empty: the vision section's, else default-640x480"));
  }
};

// L_θu of θu = Log(R_C*C) for the body angular velocity ω (R_C*C ← R_C*C Exp(ω dt)):
//     d(θu)/dt = L_θu ω,   L_θu = I + (θ/2)[u]× + (1 − sinc θ / sinc²(θ/2)) [u]×²,
// the inverse right Jacobian of SO(3); L_θu θu = θu.
Eigen::Matrix3d ThetaURate(const Eigen::Vector3d& theta_u);

// Projection onto a polyhedron: z* = argmin ½‖z − z0‖² s.t. A z ≥ b, by Hildreth's dual
// coordinate ascent, then polished on its active set (the equality-constrained projection,
// exact). Returns false (and z* the last iterate) when no feasible point was found.
bool ProjectOntoPolyhedron(const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
                           const Eigen::VectorXd& z0, Eigen::VectorXd* z);

// The constraint of one run (the switched strategy's mode is its state).
class VisibilityGuard {
 public:
  // points_Cs: the feature points in C*, radii_m their radii (empty: points); lambda: the
  // image points' gain (hybrid, switched).
  VisibilityGuard(const VisibilityOptions& o, const PinholeCamera& camera,
                  std::vector<Eigen::Vector3d> points_Cs, std::vector<double> radii_m,
                  double lambda);

  struct Outcome {
    UnitCommand command;
    bool active = false;      // the command differs from the nominal one
    bool infeasible = false;  // barrier: no twist met every constraint
  };
  // The command for the estimate X_C*C, from the nominal unit command and the channels' mean
  // gains (> 0).
  Outcome Constrain(const Pose& X_CsC, const UnitCommand& nominal, double gain_v, double gain_w);

  const ImageWindow& window() const { return window_; }

 private:
  struct Seen;  // the features from one pose
  Outcome Switched(const Pose& X_CsC, const UnitCommand& u, double gv, double gw);
  Outcome Hybrid(const Pose& X_CsC, const UnitCommand& u, double gv, double gw);
  Outcome Barrier(const Pose& X_CsC, const UnitCommand& u, double gv, double gw);
  // The least clearance of the decoupled motion's path from X_C*C with mean gains (gv, gw).
  double PathClearance(const Pose& X_CsC, double gv, double gw) const;

  VisibilityOptions o_;
  ImageWindow window_;
  double zone_;  // zone_px in the normalized plane
  std::vector<Eigen::Vector3d> points_Cs_;
  std::vector<double> radii_m_;  // one per point
  Eigen::Vector2d centroid_goal_;
  std::vector<Eigen::Vector2d> s_goal_;
  double lambda_;
  bool guarding_ = false;  // switched: the centring rotation is on
};

}  // namespace pulsevs::control
