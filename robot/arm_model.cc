#include "robot/arm_model.h"

#include <Eigen/SVD>
#include <cmath>
#include <filesystem>

#include "core/error.h"
#include "robot/mujoco_internal.h"
#include "robot/yaml_reader.h"

namespace pulsevs::robot {
namespace {

// A temporary mjData at configuration q with position-dependent quantities computed
// (kinematics, centres of mass, mass matrix).
class ScopedData {
 public:
  ScopedData(const ArmModelMujoco& mj, const Eigen::VectorXd& q) : m_(mj.model) {
    d_ = mj_makeData(m_);
    PULSEVS_CHECK(d_ != nullptr);
    for (int i = 0; i < static_cast<int>(mj.qpos_adr.size()); ++i) d_->qpos[mj.qpos_adr[i]] = q[i];
    mj_forward(m_, d_);
  }
  ~ScopedData() { mj_deleteData(d_); }
  ScopedData(const ScopedData&) = delete;
  ScopedData& operator=(const ScopedData&) = delete;
  mjData* get() const { return d_; }

 private:
  const mjModel* m_;
  mjData* d_;
};

Pose SitePose(const mjData* d, int site) {
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R(r, c) = d->site_xmat[9 * site + 3 * r + c];
  }
  // MuJoCo's rotation is orthonormal to round-off; re-orthonormalise for Pose's check.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(R, Eigen::ComputeFullU | Eigen::ComputeFullV);
  R = svd.matrixU() * svd.matrixV().transpose();
  return Pose(R, Eigen::Vector3d(d->site_xpos[3 * site], d->site_xpos[3 * site + 1],
                                 d->site_xpos[3 * site + 2]));
}

JointSpec ReadJoint(const YamlReader& y) {
  JointSpec j;
  j.name = y.String("name");
  const std::string type = y.String("type");
  if (type == "revolute") {
    j.dh.type = JointType::kRevolute;
  } else if (type == "prismatic") {
    j.dh.type = JointType::kPrismatic;
  } else {
    y.Fail("type", "expected revolute or prismatic");
  }
  const YamlReader dh = y.Map("dh");
  j.dh.d = dh.Number("d");
  j.dh.a = dh.Number("a");
  j.dh.alpha = dh.Number("alpha");
  j.dh.theta = dh.Number("theta");
  dh.CheckNoUnknownKeys();
  const std::vector<double> lim = y.Numbers("limits", 2);
  if (!(lim[0] < lim[1])) y.Fail("limits", "expected [lower, upper] with lower < upper");
  j.dh.lower = lim[0];
  j.dh.upper = lim[1];
  j.max_speed = y.Positive("max_speed");
  j.max_torque = y.Positive("max_torque");
  j.armature = y.NonNegative("armature");
  const YamlReader drive = y.Map("drive");
  j.drive.bandwidth_hz = drive.Positive("bandwidth_hz");
  j.drive.damping_ratio = drive.Positive("damping_ratio");
  drive.CheckNoUnknownKeys();
  const YamlReader f = y.Map("friction");
  j.friction.coulomb = f.NonNegative("coulomb");
  j.friction.breakaway = f.NonNegative("breakaway");
  if (j.friction.breakaway < j.friction.coulomb) {
    f.Fail("breakaway", "expected a number >= coulomb (the static level)");
  }
  j.friction.viscous = f.NonNegative("viscous");
  j.friction.stribeck_velocity = f.Positive("stribeck_velocity");
  f.CheckNoUnknownKeys();
  y.CheckNoUnknownKeys();
  return j;
}

}  // namespace

ArmModel::ArmModel() : mujoco_(std::make_unique<ArmModelMujoco>()) {}
ArmModel::~ArmModel() = default;

std::shared_ptr<const ArmModel> ArmModel::Load(const std::string& yaml_path) {
  const YamlReader y = YamlReader::Load(yaml_path);
  std::shared_ptr<ArmModel> arm(new ArmModel());
  arm->yaml_path_ = yaml_path;
  arm->name_ = y.String("name");
  const std::string mjcf = y.String("mjcf");
  const std::string site = y.String("flange_site");
  arm->physics_step_ = y.Positive("physics_step");
  if (arm->physics_step_ > 0.01) y.Fail("physics_step", "expected a step <= 0.01 s");
  Pose X_B0;
  if (y.Has("base")) {
    const YamlReader base = y.Map("base");
    const std::vector<double> t = base.Numbers("translation", 3);
    const std::vector<double> r = base.Numbers("theta_u", 3);
    base.CheckNoUnknownKeys();
    X_B0 = Pose::FromTranslationThetaU(Eigen::Vector3d(t[0], t[1], t[2]),
                                       Eigen::Vector3d(r[0], r[1], r[2]));
  }
  std::vector<DhJoint> dh;
  for (const YamlReader& jy : y.Maps("joints")) {
    arm->joints_.push_back(ReadJoint(jy));
    dh.push_back(arm->joints_.back().dh);
  }
  const int n = static_cast<int>(dh.size());
  const std::vector<double> home = y.Numbers("home", n);
  arm->home_ = Eigen::Map<const Eigen::VectorXd>(home.data(), n);
  arm->chain_ = DhChain(dh, X_B0);
  if (!arm->chain_.WithinLimits(arm->home_))
    y.Fail("home", "expected a configuration within the limits");

  // The MJCF, relative to robot.yaml.
  const std::string mjcf_path =
      (std::filesystem::path(yaml_path).parent_path() / mjcf).lexically_normal().string();
  if (!std::filesystem::is_regular_file(mjcf_path)) {
    y.Fail("mjcf", "expected an MJCF file relative to robot.yaml (" + mjcf_path + " not found)");
  }
  char error[1000] = "";
  mjModel* m = mj_loadXML(mjcf_path.c_str(), nullptr, error, sizeof(error));
  if (m == nullptr) {
    std::string what = "expected an MJCF file MuJoCo loads: ";
    for (const char* c = error; *c != '\0'; ++c) what += (*c == '\n' ? ' ' : *c);
    while (!what.empty() && what.back() == ' ') what.pop_back();
    y.Fail("mjcf", what);
  }
  ArmModelMujoco& mj = *arm->mujoco_;
  mj.model = m;
  if (m->nq != n || m->nv != n || m->njnt != n) {
    y.Fail("mjcf", "expected " + std::to_string(n) + " joints as in `joints`, the MJCF has " +
                       std::to_string(m->njnt));
  }
  mj.flange_site = mj_name2id(m, mjOBJ_SITE, site.c_str());
  if (mj.flange_site < 0) y.Fail("flange_site", "expected the name of a site of the MJCF");
  int previous_body = 0;
  for (int i = 0; i < n; ++i) {
    const JointSpec& js = arm->joints_[i];
    const int id = mj_name2id(m, mjOBJ_JOINT, js.name.c_str());
    const std::string key = "joints[" + std::to_string(i) + "].name";
    if (id < 0) y.Fail("mjcf", "expected a joint named '" + js.name + "' (" + key + ")");
    const int want = js.dh.type == JointType::kRevolute ? mjJNT_HINGE : mjJNT_SLIDE;
    if (m->jnt_type[id] != want) {
      y.Fail("mjcf", "joint '" + js.name + "' is not a " + ToString(js.dh.type) + " joint");
    }
    const int body = m->jnt_bodyid[id];
    if (m->body_parentid[body] != previous_body) {
      y.Fail("mjcf", "joint '" + js.name + "' is not on the next link of the chain");
    }
    previous_body = body;
    if (m->jnt_qposadr[id] != i || m->jnt_dofadr[id] != i) {
      y.Fail("mjcf", "expected joint '" + js.name + "' to be joint " + std::to_string(i) +
                         " of the MJCF (chain order)");
    }
    mj.qpos_adr.push_back(m->jnt_qposadr[id]);
    mj.dof_adr.push_back(m->jnt_dofadr[id]);
    mj.body.push_back(body);
    m->dof_armature[m->jnt_dofadr[id]] = js.armature;
    m->dof_damping[m->jnt_dofadr[id]] = 0.0;
    m->dof_frictionloss[m->jnt_dofadr[id]] = 0.0;
  }
  // The dynamics pulsevs assumes: Euler, no constraints, its own friction.
  m->opt.timestep = arm->physics_step_;
  m->opt.integrator = mjINT_EULER;
  m->opt.disableflags |= mjDSBL_CONTACT | mjDSBL_LIMIT | mjDSBL_FRICTIONLOSS | mjDSBL_EQUALITY;
  // Recompute the model constants that depend on the armature: for a "simple" body (one
  // dof, diagonal inertia) MuJoCo uses the precomputed dof_M0 instead of running the
  // composite rigid-body pass, so a changed dof_armature would otherwise be ignored.
  {
    mjData* d = mj_makeData(m);
    PULSEVS_CHECK(d != nullptr);
    mj_setConst(m, d);
    mj_deleteData(d);
  }

  // The body tree must be the DH kinematics.
  std::vector<Eigen::VectorXd> checks = {Eigen::VectorXd::Zero(n), arm->home_};
  Eigen::VectorXd q1(n), q2(n);
  for (int i = 0; i < n; ++i) {
    const DhJoint& j = dh[i];
    const double lo = std::max(j.lower, -3.0), hi = std::min(j.upper, 3.0);
    q1[i] = lo + (hi - lo) * (0.2 + 0.1 * i);
    q2[i] = lo + (hi - lo) * (0.9 - 0.13 * i);
  }
  checks.push_back(q1);
  checks.push_back(q2);
  for (const Eigen::VectorXd& q : checks) {
    const Pose X_dh = arm->chain_.Fk(q);
    const Pose X_mj = arm->MujocoFlangePose(q);
    const double dp = (X_dh.translation() - X_mj.translation()).norm();
    const double dr = (X_dh.rotation() - X_mj.rotation()).norm();
    if (!(dp < 1e-9 && dr < 1e-9)) {
      std::string what = "expected a body tree matching the DH table; its flange site is off by ";
      what += std::to_string(dp) + " m, " + std::to_string(dr) + " (rotation) at q =";
      for (int i = 0; i < n; ++i) {
        what += ' ';
        what += std::to_string(q[i]);
      }
      y.Fail("mjcf", what);
    }
  }
  // Drive gains from the reference inertia at home.
  const Eigen::MatrixXd M = arm->MujocoMassMatrix(arm->home_, true);
  for (int i = 0; i < n; ++i) {
    JointSpec& js = arm->joints_[i];
    const double w = 2.0 * M_PI * js.drive.bandwidth_hz;
    js.reference_inertia = M(i, i);
    js.kp = 2.0 * js.drive.damping_ratio * w * M(i, i);
    js.ki = w * w * M(i, i);
    if (w * arm->physics_step_ > 0.5) {
      y.Fail("joints", "joint '" + js.name +
                           "': drive.bandwidth_hz is too high for the "
                           "physics step (need 2π·bandwidth·step <= 0.5)");
    }
  }
  y.CheckNoUnknownKeys();
  return arm;
}

Eigen::VectorXd ArmModel::max_speed() const {
  Eigen::VectorXd v(dof());
  for (int i = 0; i < dof(); ++i) v[i] = joints_[i].max_speed;
  return v;
}

Pose ArmModel::MujocoFlangePose(const Eigen::VectorXd& q) const {
  PULSEVS_CHECK(q.size() == dof());
  ScopedData d(*mujoco_, q);
  return SitePose(d.get(), mujoco_->flange_site);
}

Eigen::MatrixXd ArmModel::MujocoMassMatrix(const Eigen::VectorXd& q, bool with_armature) const {
  PULSEVS_CHECK(q.size() == dof());
  ScopedData d(*mujoco_, q);
  const mjModel* m = mujoco_->model;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> full(m->nv, m->nv);
  mj_fullM(m, full.data(), d.get()->qM);
  Eigen::MatrixXd out(dof(), dof());
  for (int i = 0; i < dof(); ++i) {
    for (int j = 0; j < dof(); ++j) out(i, j) = full(mujoco_->dof_adr[i], mujoco_->dof_adr[j]);
    if (!with_armature) out(i, i) -= m->dof_armature[mujoco_->dof_adr[i]];
  }
  return out;
}

Eigen::VectorXd ArmModel::MujocoGravity(const Eigen::VectorXd& q) const {
  ScopedData d(*mujoco_, q);  // q̇ = 0: qfrc_bias is gravity alone
  Eigen::VectorXd g(dof());
  for (int i = 0; i < dof(); ++i) g[i] = d.get()->qfrc_bias[mujoco_->dof_adr[i]];
  return g;
}

std::vector<LinkInertia> ArmModel::Links() const {
  const mjModel* m = mujoco_->model;
  std::vector<LinkInertia> out;
  for (int b : mujoco_->body) {
    LinkInertia l;
    l.mass = m->body_mass[b];
    l.com = Eigen::Vector3d(m->body_ipos[3 * b], m->body_ipos[3 * b + 1], m->body_ipos[3 * b + 2]);
    const Eigen::Quaterniond iq(m->body_iquat[4 * b], m->body_iquat[4 * b + 1],
                                m->body_iquat[4 * b + 2], m->body_iquat[4 * b + 3]);
    const Eigen::Matrix3d R = iq.toRotationMatrix();
    const Eigen::Vector3d I(m->body_inertia[3 * b], m->body_inertia[3 * b + 1],
                            m->body_inertia[3 * b + 2]);
    l.inertia = R * I.asDiagonal() * R.transpose();
    out.push_back(l);
  }
  return out;
}

}  // namespace pulsevs::robot
