// Kinematics and rigid-body dynamics of the robot models against independent oracles: the
// published DH table (written out here), orocos KDL, and MuJoCo's own body tree.
#include <gtest/gtest.h>

#include <cmath>
#include <kdl/chain.hpp>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <random>

#include "robot/arm_model.h"
#include "robot/kinematics.h"
#include "sim/robot_file.h"

namespace pulsevs::robot {
namespace {

std::shared_ptr<const ArmModel> LoadArm(const std::string& name) {
  return sim::LoadArmModel(std::string(PULSEVS_SOURCE_DIR) + "/assets/robots/" + name +
                           "/robot.yaml");
}

Eigen::VectorXd RandomQ(const ArmModel& arm, std::mt19937_64& rng) {
  Eigen::VectorXd q(arm.dof());
  for (int i = 0; i < arm.dof(); ++i) {
    const DhJoint& j = arm.chain().joints()[i];
    std::uniform_real_distribution<double> u(std::max(j.lower, -M_PI), std::min(j.upper, M_PI));
    q[i] = u(rng);
  }
  return q;
}

// Universal Robots' published UR5e table, independent of robot.yaml.
Eigen::Matrix4d PublishedUr5eFk(const Eigen::VectorXd& q) {
  const double d[6] = {0.1625, 0, 0, 0.1333, 0.0997, 0.0996};
  const double a[6] = {0, -0.425, -0.3922, 0, 0, 0};
  const double alpha[6] = {M_PI / 2, 0, 0, M_PI / 2, -M_PI / 2, 0};
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  for (int i = 0; i < 6; ++i) {
    Eigen::Affine3d A = Eigen::Affine3d::Identity();
    A.rotate(Eigen::AngleAxisd(q[i], Eigen::Vector3d::UnitZ()));
    A.translate(Eigen::Vector3d(0, 0, d[i]));
    A.translate(Eigen::Vector3d(a[i], 0, 0));
    A.rotate(Eigen::AngleAxisd(alpha[i], Eigen::Vector3d::UnitX()));
    T = T * A.matrix();
  }
  return T;
}

// The same chain for KDL: a fixed segment for X_B0, then one segment per DH row with
// KDL's Frame::DH(a, α, d, θ) and the links' inertias (DH frame i = the segment's tip).
KDL::Chain KdlChain(const ArmModel& arm) {
  KDL::Chain chain;
  const Pose& X = arm.chain().X_B0();
  const Eigen::Matrix3d& R = X.rotation();
  chain.addSegment(KDL::Segment(
      KDL::Joint(KDL::Joint::Fixed),
      KDL::Frame(KDL::Rotation(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0),
                               R(2, 1), R(2, 2)),
                 KDL::Vector(X.translation().x(), X.translation().y(), X.translation().z()))));
  const std::vector<LinkInertia> links = arm.Links();
  for (int i = 0; i < arm.dof(); ++i) {
    const DhJoint& j = arm.chain().joints()[i];
    const LinkInertia& l = links[i];
    const KDL::RotationalInertia I(l.inertia(0, 0), l.inertia(1, 1), l.inertia(2, 2),
                                   l.inertia(0, 1), l.inertia(0, 2), l.inertia(1, 2));
    const KDL::RigidBodyInertia rb(l.mass, KDL::Vector(l.com.x(), l.com.y(), l.com.z()), I);
    const bool revolute = j.type == JointType::kRevolute;
    // KDL applies the joint before f_tip: Rot_z(q)·DH(θ0) = DH(θ0 + q); Trans_z(q)·DH(d0).
    chain.addSegment(KDL::Segment(KDL::Joint(revolute ? KDL::Joint::RotZ : KDL::Joint::TransZ),
                                  KDL::Frame::DH(j.a, j.alpha, j.d, j.theta), rb));
  }
  return chain;
}

KDL::JntArray ToKdl(const Eigen::VectorXd& q) {
  KDL::JntArray a(q.size());
  for (int i = 0; i < q.size(); ++i) a(i) = q[i];
  return a;
}

TEST(RobotKinematics, Ur5eFkMatchesPublishedDhTable) {
  const auto arm = LoadArm("ur5e");
  ASSERT_EQ(arm->dof(), 6);
  std::mt19937_64 rng(11);
  for (int k = 0; k < 200; ++k) {
    const Eigen::VectorXd q = RandomQ(*arm, rng);
    const Eigen::Matrix4d T = PublishedUr5eFk(q);
    const Pose X = arm->X_BE(q);
    EXPECT_LT((X.translation() - T.topRightCorner<3, 1>()).norm(), 1e-9);
    EXPECT_LT((X.rotation() - T.topLeftCorner<3, 3>()).norm(), 1e-9);
  }
  // One value by hand: at q = 0 the flange sits at (a2 + a3, −(d4 + d6), d1 − d5).
  const Pose X0 = arm->X_BE(Eigen::VectorXd::Zero(6));
  EXPECT_LT((X0.translation() - Eigen::Vector3d(-0.8172, -0.2329, 0.0628)).norm(), 1e-12);
}

class BothArms : public ::testing::TestWithParam<const char*> {};
INSTANTIATE_TEST_SUITE_P(Robots, BothArms, ::testing::Values("ur5e", "gantry-wrist"));

TEST_P(BothArms, FkMatchesKdlAndMujocoSite) {
  const auto arm = LoadArm(GetParam());
  const KDL::Chain chain = KdlChain(*arm);
  KDL::ChainFkSolverPos_recursive fk(chain);
  std::mt19937_64 rng(12);
  for (int k = 0; k < 100; ++k) {
    const Eigen::VectorXd q = RandomQ(*arm, rng);
    const Pose X = arm->X_BE(q);
    KDL::Frame F;
    ASSERT_GE(fk.JntToCart(ToKdl(q), F), 0);
    for (int r = 0; r < 3; ++r) {
      EXPECT_NEAR(X.translation()[r], F.p(r), 1e-9);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(X.rotation()(r, c), F.M(r, c), 1e-9);
    }
    const Pose Xm = arm->MujocoFlangePose(q);
    EXPECT_LT((X.translation() - Xm.translation()).norm(), 1e-9);
    EXPECT_LT((X.rotation() - Xm.rotation()).norm(), 1e-9);
  }
}

TEST_P(BothArms, JacobianMatchesFiniteDifferencesAndKdl) {
  const auto arm = LoadArm(GetParam());
  const KDL::Chain chain = KdlChain(*arm);
  KDL::ChainJntToJacSolver jac(chain);
  std::mt19937_64 rng(13);
  const double h = 1e-6;
  for (int k = 0; k < 50; ++k) {
    const Eigen::VectorXd q = RandomQ(*arm, rng);
    const Matrix6Xd J = arm->JacobianE(q);
    const Pose X = arm->X_BE(q);
    for (int i = 0; i < arm->dof(); ++i) {
      Eigen::VectorXd qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      // Body twist of E: Log(X⁻¹ X(q ± h e_i)) / (±h), central.
      const Vector6d fd =
          ((X.inverse() * arm->X_BE(qp)).Log() - (X.inverse() * arm->X_BE(qm)).Log()) / (2 * h);
      EXPECT_LT((fd - J.col(i)).norm(), 1e-8) << "joint " << i;
    }
    // KDL: twist of the end point expressed in the base; rotate into E.
    KDL::Jacobian Jk(arm->dof());
    ASSERT_GE(jac.JntToJac(ToKdl(q), Jk), 0);
    const Eigen::Matrix3d R_EB = X.rotation().transpose();
    for (int i = 0; i < arm->dof(); ++i) {
      const Eigen::Vector3d v(Jk(0, i), Jk(1, i), Jk(2, i)), w(Jk(3, i), Jk(4, i), Jk(5, i));
      EXPECT_LT((R_EB * v - J.col(i).head<3>()).norm(), 1e-12);
      EXPECT_LT((R_EB * w - J.col(i).tail<3>()).norm(), 1e-12);
    }
  }
}

TEST_P(BothArms, MassMatrixAndGravityMatchKdl) {
  const auto arm = LoadArm(GetParam());
  const KDL::Chain chain = KdlChain(*arm);
  KDL::ChainDynParam dyn(chain, KDL::Vector(0, 0, -9.81));
  std::mt19937_64 rng(14);
  for (int k = 0; k < 50; ++k) {
    const Eigen::VectorXd q = RandomQ(*arm, rng);
    const Eigen::MatrixXd M = arm->MujocoMassMatrix(q, false);
    const Eigen::MatrixXd Ma = arm->MujocoMassMatrix(q, true);
    KDL::JntSpaceInertiaMatrix H(arm->dof());
    ASSERT_GE(dyn.JntToMass(ToKdl(q), H), 0);
    KDL::JntArray g(arm->dof());
    ASSERT_GE(dyn.JntToGravity(ToKdl(q), g), 0);
    const Eigen::VectorXd gm = arm->MujocoGravity(q);
    for (int i = 0; i < arm->dof(); ++i) {
      for (int j = 0; j < arm->dof(); ++j) {
        EXPECT_NEAR(M(i, j), H(i, j), 1e-9 * (1.0 + std::abs(H(i, j)))) << i << "," << j;
      }
      // With armature: KDL's link inertia plus robot.yaml's reflected rotor inertia.
      EXPECT_NEAR(Ma(i, i), H(i, i) + arm->joints()[i].armature, 1e-9 * (1.0 + Ma(i, i)));
      EXPECT_NEAR(gm[i], g(i), 1e-9 * (1.0 + std::abs(g(i)))) << i;
    }
  }
}

TEST(RobotKinematics, Ur5eLinkMassesAndCentresArePublishedOnes) {
  const auto arm = LoadArm("ur5e");
  const std::vector<LinkInertia> links = arm->Links();
  const double mass[6] = {3.761, 8.058, 2.846, 1.37, 1.3, 0.365};
  const double com[6][3] = {{0, -0.02561, 0.00193}, {0.2125, 0, 0.11336}, {0.15, 0, 0.0265},
                            {0, -0.0018, 0.01634},  {0, 0.0018, 0.01634}, {0, 0, -0.001159}};
  ASSERT_EQ(links.size(), 6u);
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(links[i].mass, mass[i], 1e-12);
    EXPECT_LT((links[i].com - Eigen::Vector3d(com[i][0], com[i][1], com[i][2])).norm(), 1e-12);
  }
}

TEST(RobotKinematics, GantryJacobianIsBlockDiagonal) {
  const auto arm = LoadArm("gantry-wrist");
  std::mt19937_64 rng(15);
  for (int k = 0; k < 50; ++k) {
    const Matrix6Xd J = arm->JacobianE(RandomQ(*arm, rng));
    const Eigen::Matrix3d upper_right = J.topRightCorner<3, 3>();
    const Eigen::Matrix3d lower_left = J.bottomLeftCorner<3, 3>();
    const Eigen::Matrix3d carriages = J.topLeftCorner<3, 3>();
    EXPECT_LT(upper_right.norm(), 1e-15);
    EXPECT_LT(lower_left.norm(), 1e-15);
    EXPECT_GT(std::abs(carriages.determinant()), 0.999);  // orthonormal carriage axes
  }
  // The UR5e is not: the same blocks are far from zero.
  const auto ur = LoadArm("ur5e");
  const Matrix6Xd Ju = ur->JacobianE(ur->home());
  const Eigen::Matrix3d ur_upper_right = Ju.topRightCorner<3, 3>();
  EXPECT_GT(ur_upper_right.norm(), 0.05);
}

TEST_P(BothArms, IkReachesRandomPosesDeterministically) {
  const auto arm = LoadArm(GetParam());
  std::mt19937_64 rng(16);
  for (int k = 0; k < 10; ++k) {
    const Eigen::VectorXd q_true = RandomQ(*arm, rng);
    const Pose target = arm->X_BE(q_true);
    const IkResult r = SolveIk(arm->chain(), target, arm->home());
    ASSERT_TRUE(r.converged) << r.message;
    const Pose X = arm->X_BE(r.q);
    EXPECT_LT((X.translation() - target.translation()).norm(), 1e-10);
    EXPECT_LT((X.rotation() - target.rotation()).norm(), 1e-10);
    EXPECT_TRUE(arm->chain().WithinLimits(r.q));
    EXPECT_NEAR(r.sigma_min, SingularValues(arm->JacobianE(r.q)).tail<1>()[0], 1e-12);
    const IkResult again = SolveIk(arm->chain(), target, arm->home());
    EXPECT_EQ(again.q, r.q);
    // Seeded at the generating configuration (a solution already), the choice scores at
    // least as well as it: it prefers better-conditioned configurations when there are any.
    const IkResult from_true = SolveIk(arm->chain(), target, q_true);
    ASSERT_TRUE(from_true.converged);
    const IkOptions o;
    auto score = [&](const Eigen::VectorXd& q) {
      double m = 1e300;
      for (int i = 0; i < arm->dof(); ++i) {
        const DhJoint& j = arm->chain().joints()[i];
        m = std::min(m, std::min(q[i] - j.lower, j.upper - q[i]));
      }
      return SingularValues(arm->JacobianE(q)).tail<1>()[0] * std::min(1.0, m / o.limit_margin);
    };
    EXPECT_GE(score(from_true.q), score(q_true) - 1e-12);
  }
}

TEST(RobotKinematics, IkTurnsRevoluteJointsAwayFromTheirLimits) {
  // Seeded 0.08 rad from joint 1's +2π limit: the same pose with q1 − 2π is as good
  // kinematically and far from both limits; the solver must take it.
  const auto arm = LoadArm("ur5e");
  Eigen::VectorXd q(6);
  q << 2 * M_PI - 0.08, -1.2, 1.4, -1.5, -1.4, 0.3;
  const IkResult r = SolveIk(arm->chain(), arm->X_BE(q), q);
  ASSERT_TRUE(r.converged);
  EXPECT_NEAR(r.q[0], q[0] - 2 * M_PI, 1e-9);
  EXPECT_GT(r.min_margin, 1.0);
  EXPECT_LT((arm->X_BE(r.q).translation() - arm->X_BE(q).translation()).norm(), 1e-10);
}

}  // namespace
}  // namespace pulsevs::robot
