// Eq. 22 on the joints: q̇ = (ᶜV_e ᵉJ_e)⁺ ξ_C, damping near singularities, speed limits, and
// the gantry's per-channel split.
#include "control/joint_law.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <random>
#include <vector>

#include "robot/arm_model.h"
#include "sim/robot_file.h"
#include "test_util.h"

namespace pulsevs::control {
namespace {

using robot::ArmModel;
using Matrix6Xd = Eigen::Matrix<double, 6, Eigen::Dynamic>;

std::shared_ptr<const ArmModel> LoadArm(const std::string& name) {
  return sim::LoadArmModel(std::string(PULSEVS_SOURCE_DIR) + "/assets/robots/" + name +
                           "/robot.yaml");
}

Vector6d RandomTwist(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 0.1);
  Vector6d x;
  for (int i = 0; i < 6; ++i) x[i] = n(rng);
  return x;
}

Pose Mount() {  // a camera 8 cm ahead of the flange and 3 cm aside, turned
  return Pose::FromTranslationThetaU(Eigen::Vector3d(0.03, 0.0, 0.08),
                                     Eigen::Vector3d(0.1, -0.2, 0.3));
}

TEST(JointLaw, TwistTransformMapsFlangeMotionToCameraMotion) {
  // Move the flange by Exp(ξ_E δ); the camera moves by X_CE Exp(ξ_E δ) X_EC = Exp(ξ_C δ).
  const Pose X_EC = Mount();
  const Eigen::Matrix<double, 6, 6> V = TwistTransformCE(X_EC);
  std::mt19937_64 rng(1);
  const double d = 1e-6;
  for (int k = 0; k < 20; ++k) {
    const Vector6d xi_E = RandomTwist(rng);
    const Pose step = Pose::Exp(xi_E.head<3>(), xi_E.tail<3>(), d);
    const Vector6d xi_C = (X_EC.inverse() * step * X_EC).Log() / d;
    EXPECT_LT((V * xi_E - xi_C).norm(), 1e-8);
  }
}

TEST(JointLaw, RealisesTheCameraTwistAwayFromSingularities) {
  const auto arm = LoadArm("ur5e");
  const Matrix6Xd J = arm->JacobianE(arm->home());
  JointLawOptions o;
  std::mt19937_64 rng(2);
  for (int k = 0; k < 20; ++k) {
    const Vector6d xi = RandomTwist(rng);
    const JointLawResult r = JointVelocities(xi, Mount(), J, o);
    EXPECT_FALSE(r.damped);
    EXPECT_FALSE(r.saturated);
    EXPECT_GT(r.sigma_min, o.singular_threshold);
    EXPECT_LT((TwistTransformCE(Mount()) * J * r.qd - xi).norm(), 1e-12);
  }
}

TEST(JointLaw, IsEquation22WithTheInteractionMatrix) {
  // −(L A)⁺ K e = A⁻¹ ξ_C with ξ_C = −K L⁻¹ e, L = diag(−I, −L_ω(θu)) and K = diag(g_v I, g_ω I).
  const auto arm = LoadArm("ur5e");
  const Matrix6Xd A = TwistTransformCE(Mount()) * arm->JacobianE(arm->home());
  const Eigen::Vector3d tu(0.3, -0.2, 0.4);
  const double th = tu.norm();
  const Eigen::Matrix3d ux = Skew(tu / th);
  const double sinc = std::sin(th) / th, sinc2 = std::sin(th / 2) / (th / 2);
  const Eigen::Matrix3d Lw =
      Eigen::Matrix3d::Identity() - th / 2 * ux + (1 - sinc / (sinc2 * sinc2)) * ux * ux;
  Eigen::Matrix<double, 6, 6> L = Eigen::Matrix<double, 6, 6>::Zero();
  L.topLeftCorner<3, 3>() = -Eigen::Matrix3d::Identity();
  L.bottomRightCorner<3, 3>() = -Lw;
  Vector6d e;
  e << 0.05, -0.02, 0.1, tu;
  Eigen::Matrix<double, 6, 6> K = Eigen::Matrix<double, 6, 6>::Zero();
  K.diagonal() << 0.4, 0.4, 0.4, 1.3, 1.3, 1.3;
  const Vector6d paper = -(L * A).completeOrthogonalDecomposition().pseudoInverse() * K * e;
  const Vector6d xi_C = -K * L.inverse() * e;
  const JointLawResult r = JointVelocities(xi_C, Mount(), arm->JacobianE(arm->home()), {});
  EXPECT_LT((r.qd - paper).norm(), 1e-10 * paper.norm());
}

// One decomposition per Jacobian serves every twist of a tick: applied in any order, the
// factor gives the damped least-squares solve Aᵀ(AAᵀ + λ²I)⁻¹ξ (A = V_CE ᵉJ_e, solved
// directly here) for each twist, near a singularity (damped) too, and the command is
// linear in the twist where no joint saturates.
TEST(JointLaw, AFactorServesManyTwistsAsFreshLaws) {
  const auto arm = LoadArm("ur5e");
  const Eigen::VectorXd home = arm->home();
  std::mt19937_64 rng(5);
  for (double q5 : {home[4], 1e-4}) {
    Eigen::VectorXd q = home;
    q[4] = q5;
    const Matrix6Xd J = arm->JacobianE(q);
    const JointLawOptions o;
    const JointLawFactor f(Mount(), J, o);
    const Matrix6Xd A = TwistTransformCE(Mount()) * J;
    std::vector<Vector6d> xis;
    for (int k = 0; k < 6; ++k) xis.push_back(RandomTwist(rng));
    for (int pass = 0; pass < 2; ++pass) {
      for (const Vector6d& xi : xis) {
        const JointLawResult a = f.Apply(xi);
        EXPECT_EQ(a.damped, q5 == 1e-4);
        const Eigen::Matrix<double, 6, 6> G =
            A * A.transpose() + a.lambda * a.lambda * Eigen::Matrix<double, 6, 6>::Identity();
        const Eigen::VectorXd ref = A.transpose() * G.partialPivLu().solve(xi);
        EXPECT_LT((a.qd - ref).norm(), 1e-9 * ref.norm()) << "q5 " << q5;
      }
    }
    const Eigen::VectorXd sum = f.Apply(xis[0] + xis[1]).qd;
    EXPECT_LT((sum - f.Apply(xis[0]).qd - f.Apply(xis[1]).qd).norm(), 1e-9 * (1.0 + sum.norm()));
  }
}

TEST(JointLaw, DampsOnlyBelowTheThresholdAndStaysBounded) {
  const auto arm = LoadArm("ur5e");
  Eigen::VectorXd q = arm->home();
  q[4] = 1e-4;  // wrist singularity (q5 = 0)
  const Matrix6Xd J = arm->JacobianE(q);
  JointLawOptions o;
  Vector6d xi;
  xi << 0.0, 0.0, 0.0, 0.05, 0.02, -0.03;
  const JointLawResult r = JointVelocities(xi, Pose::Identity(), J, o);
  EXPECT_LT(r.sigma_min, 1e-3);
  EXPECT_TRUE(r.damped);
  EXPECT_GT(r.lambda, 0.0);
  EXPECT_LT(r.qd.norm(), 50.0);  // the plain inverse gives hundreds of rad/s here
  o.singular_threshold = 0.0;
  const JointLawResult plain = JointVelocities(xi, Pose::Identity(), J, o);
  EXPECT_FALSE(plain.damped);
  EXPECT_GT(plain.qd.norm(), 100.0);
}

TEST(JointLaw, SaturationScalesTheWholeVector) {
  const auto arm = LoadArm("ur5e");
  const Matrix6Xd J = arm->JacobianE(arm->home());
  JointLawOptions o;
  Vector6d xi;
  xi << 0.8, -0.5, 0.3, 2.0, -1.0, 1.5;
  const JointLawResult free = JointVelocities(xi, Mount(), J, o);
  o.max_speed = arm->max_speed();
  const JointLawResult r = JointVelocities(xi, Mount(), J, o);
  ASSERT_TRUE(r.saturated);
  EXPECT_LT(r.scale, 1.0);
  EXPECT_NEAR((r.qd.cwiseAbs().array() / o.max_speed.array()).maxCoeff(), 1.0, 1e-12);
  EXPECT_LT((r.qd - r.scale * free.qd).norm(), 1e-12);
  o.max_speed.resize(5);
  o.max_speed.setOnes();
  EXPECT_FALSE(test::ErrorOf([&] { JointVelocities(xi, Mount(), J, o); }).empty());
}

TEST(JointLaw, GantryWithTheCameraAtTheFlangeKeepsTheChannelsApart) {
  // C at E (rotated mount, p_CE = 0): joints 1–3 carry only v, joints 4–6 only ω, so
  // modulating the joints channel by channel equals modulating the camera twist.
  const auto arm = LoadArm("gantry-wrist");
  const Pose X_EC =
      Pose::FromTranslationThetaU(Eigen::Vector3d::Zero(), Eigen::Vector3d(0.4, -0.1, 0.7));
  std::mt19937_64 rng(4);
  for (int k = 0; k < 20; ++k) {
    Eigen::VectorXd q = arm->home();
    for (int i = 0; i < 6; ++i) q[i] += 0.1 * std::sin(3.0 * k + i);
    const Matrix6Xd J = arm->JacobianE(q);
    const Vector6d xi = RandomTwist(rng);
    Vector6d only_v = xi, only_w = xi;
    only_v.tail<3>().setZero();
    only_w.head<3>().setZero();
    const Eigen::VectorXd qd = JointVelocities(xi, X_EC, J, {}).qd;
    const Eigen::VectorXd qv = JointVelocities(only_v, X_EC, J, {}).qd;
    const Eigen::VectorXd qw = JointVelocities(only_w, X_EC, J, {}).qd;
    EXPECT_LT(qv.tail<3>().norm(), 1e-12);
    EXPECT_LT(qw.head<3>().norm(), 1e-12);
    const double gv = 0.35, gw = 1.7;  // one PWM instant's channel gains
    Vector6d modulated = xi;
    modulated.head<3>() *= gv;
    modulated.tail<3>() *= gw;
    const Eigen::VectorXd qm = JointVelocities(modulated, X_EC, J, {}).qd;
    EXPECT_LT((qm.head<3>() - gv * qd.head<3>()).norm(), 1e-12);
    EXPECT_LT((qm.tail<3>() - gw * qd.tail<3>()).norm(), 1e-12);
  }
  // On the UR5e every joint mixes both channels.
  const auto ur = LoadArm("ur5e");
  Vector6d v_only = Vector6d::Zero();
  v_only[0] = 0.1;
  const Eigen::VectorXd qu =
      JointVelocities(v_only, Pose::Identity(), ur->JacobianE(ur->home()), {}).qd;
  EXPECT_GT(qu.tail<3>().norm(), 1e-3);
}

}  // namespace
}  // namespace pulsevs::control
