#include "sim/run_output.h"

#include <cmath>
#include <limits>

#include "control/pbvs.h"
#include "core/camera.h"
#include "io/file.h"
#include "io/yaml_util.h"
#include "sim/robot_settings.h"

namespace pulsevs::sim {

std::vector<Eigen::Vector3d> PointsInDesiredFrame(const control::ExperimentOptions& o) {
  std::vector<Eigen::Vector3d> out;
  const Pose X_CsT = o.X_CsT();
  for (const Eigen::Vector3d& p : o.PointsT()) out.push_back(X_CsT * p);
  return out;
}

namespace {

std::vector<io::NumericTable::Column> TraceColumns(std::size_t points, bool vision,
                                                   const std::vector<std::string>& statuses,
                                                   const std::vector<std::string>& plant) {
  using Kind = io::NumericTable::Kind;
  std::vector<io::NumericTable::Column> c;
  for (const char* n : {"t", "tx", "ty", "tz", "rx", "ry", "rz", "vx", "vy", "vz", "wx", "wy", "wz",
                        "gain_v", "gain_w", "px", "py"}) {
    c.push_back({n});
  }
  for (std::size_t i = 0; i < points; ++i) {
    const std::string index = std::to_string(i);
    c.emplace_back("x" + index);
    c.emplace_back("y" + index);
  }
  if (vision) {
    for (const char* n :
         {"est_tx", "est_ty", "est_tz", "est_rx", "est_ry", "est_rz", "px_est", "py_est"}) {
      c.push_back({n});
    }
    std::vector<std::string> names = statuses;
    names.emplace_back("none");  // before the first frame
    c.push_back({"vision_status", Kind::kName, names});
  }
  for (const std::string& n : plant) c.push_back({n});
  return c;
}

}  // namespace

TraceWriter::TraceWriter(std::vector<Eigen::Vector3d> points_Cs,
                         std::vector<std::string> status_names,
                         const std::vector<std::string>& plant_columns)
    : points_Cs_(std::move(points_Cs)),
      vision_columns_(!status_names.empty()),
      no_measurement_(static_cast<double>(status_names.size())),
      table_(TraceColumns(points_Cs_.size(), vision_columns_, status_names, plant_columns)) {
  row_.reserve(table_.columns().size());
}

void TraceWriter::WriteTo(const std::string& path) {
  io::AtomicFile f(path);
  table_.WriteCsv(&f);
  f.Commit();
}

void TraceWriter::OnTick(const control::TickRecord& r) {
  const Eigen::Vector3d& t = r.X_CsC.translation();
  const Eigen::Vector3d tu = r.X_CsC.ThetaU();
  const Eigen::Vector2d p = control::FeatureCentre(r.X_CsC, points_Cs_);
  std::vector<double>& row = row_;
  row.clear();
  row.push_back(r.t);
  for (int k = 0; k < 3; ++k) row.push_back(t[k]);
  for (int k = 0; k < 3; ++k) row.push_back(tu[k]);
  for (int k = 0; k < 3; ++k) row.push_back(r.v[k]);
  for (int k = 0; k < 3; ++k) row.push_back(r.w[k]);
  row.push_back(r.gain_v);
  row.push_back(r.gain_w);
  row.push_back(p.x());
  row.push_back(p.y());
  const Pose X_CCs = r.X_CsC.inverse();
  for (const Eigen::Vector3d& P : points_Cs_) {
    const Eigen::Vector2d xy = ProjectNormalized(X_CCs * P);
    row.push_back(xy.x());
    row.push_back(xy.y());
  }
  if (vision_columns_) {
    if (r.has_estimate) {
      const Eigen::Vector3d et = r.X_CsC_estimate.translation(), eu = r.X_CsC_estimate.ThetaU();
      for (int k = 0; k < 3; ++k) row.push_back(et[k]);
      for (int k = 0; k < 3; ++k) row.push_back(eu[k]);
      const Eigen::Vector2d pe = control::FeatureCentre(r.X_CsC_estimate, points_Cs_);
      row.push_back(pe.x());
      row.push_back(pe.y());
    } else {
      row.insert(row.end(), 8, std::numeric_limits<double>::quiet_NaN());  // empty cells
    }
    row.push_back(r.measurement ? static_cast<double>(r.measurement->status) : no_measurement_);
  }
  row.insert(row.end(), r.plant_values.begin(), r.plant_values.end());
  table_.AppendRow(row);
}

TraceSet::TraceSet(const control::ExperimentOptions& o, std::vector<std::string> status_names,
                   std::vector<std::string> plant_columns)
    : points_Cs_(PointsInDesiredFrame(o)),
      status_names_(std::move(status_names)),
      plant_columns_(std::move(plant_columns)) {}

control::TickObserver* TraceSet::For(control::Modulation m) {
  auto& w = writers_[NameOf(m)];
  w = std::make_unique<TraceWriter>(points_Cs_, status_names_, plant_columns_);
  return w.get();
}

void TraceSet::WriteAll(const std::string& dir) const {
  for (const auto& [mode, w] : writers_) {
    w->WriteTo(dir + "/trace_" + mode + ".csv");
  }
}

std::vector<std::string> TraceSet::Modes() const {
  std::vector<std::string> out;
  for (const auto& [mode, w] : writers_) out.push_back(mode);
  return out;
}

TraceWriter* TraceSet::Find(const std::string& mode) const {
  const auto it = writers_.find(mode);
  return it == writers_.end() ? nullptr : it->second.get();
}

nlohmann::ordered_json SummaryInputs(const ScenarioFile& sc, const Pose& X0) {
  const control::ExperimentOptions& o = sc.options;
  nlohmann::ordered_json in;
  in["scenario"] = sc.name;
  in["scenario_file"] = sc.path.empty() ? "(built-in paper scenario)" : sc.path;
  if (sc.paper_case) {
    in["case_deg"] = {sc.paper_case->phi_xf_deg, sc.paper_case->phi_yf_deg,
                      sc.paper_case->phi_z_deg};
  }
  const Eigen::Vector3d t = X0.translation(), tu = X0.ThetaU();
  in["initial_pose_X_CsC"] = {t.x(), t.y(), t.z(), tu.x(), tu.y(), tu.z()};
  nlohmann::ordered_json pts = nlohmann::ordered_json::array();
  for (const Eigen::Vector3d& p : o.PointsT()) pts.push_back({p.x(), p.y(), p.z()});
  in["target_points_T"] = pts;
  in["desired_depth_m"] = o.depth_m;
  in["ts"] = o.time.ts;
  in["tbar"] = o.time.tbar;
  in["lambda"] = o.lambda;
  in["e_final"] = o.e_final;
  in["quantization"] = NameOf(o.quantization);
  in["duty_v_override"] = o.duty_v;
  in["duty_w_override"] = o.duty_w;
  in["pose_refresh"] = NameOf(o.refresh);
  in["latency_frames"] = o.latency_frames;
  if (o.pulse_phase_seed != 0) in["pulse_phase_seed"] = o.pulse_phase_seed;  // random phase
  in["lost_policy"] = NameOf(o.lost);
  in["max_time_s"] = o.max_time_s;
  in["stop_on_converge"] = o.stop_on_converge;
  in["converge_threshold"] = o.ConvergeThreshold();
  nlohmann::ordered_json modes = nlohmann::ordered_json::array();
  for (control::Modulation m : o.modes) modes.push_back(NameOf(m));
  in["modes"] = modes;
  if (sc.robot) in["robot"] = RobotJson(*sc.robot, X0);
  nlohmann::ordered_json j;
  j["inputs"] = in;
  return j;
}

nlohmann::ordered_json TuningJson(const control::GainTuning& g) {
  nlohmann::ordered_json j;
  j["e_v0_m"] = g.e_v0;
  j["e_w0_rad"] = g.e_w0;
  j["n_real"] = g.n_real;
  j["n_ticks"] = g.n_ticks;
  j["weight_v"] = g.weight_v;
  j["weight_w"] = g.weight_w;
  j["duty_v"] = g.duty_v;
  j["duty_w"] = g.duty_w;
  j["ratio"] = g.ratio();
  return j;
}

namespace {

nlohmann::ordered_json PoseArray(const Pose& X) {
  const Eigen::Vector3d t = X.translation(), tu = X.ThetaU();
  return {t.x(), t.y(), t.z(), tu.x(), tu.y(), tu.z()};
}

// A symmetric target: how many twins the initial pose has and each (X_C*C as [tx, ty, tz,
// rx, ry, rz]), the goal reached (0: the goal or none, k: the k-th twin) and the final errors
// from the nearest twin of the goal.
void AddTwinFields(const control::ModeRun& m, nlohmann::ordered_json* j) {
  (*j)["symmetric_twin"] = m.initial_twins.size();
  nlohmann::ordered_json twins = nlohmann::ordered_json::array();
  for (const Pose& X : m.initial_twins) twins.push_back(PoseArray(X));
  (*j)["twin_initial_poses_X_CsC"] = twins;
  (*j)["converged_to_twin"] = m.result.twin_reached;
  control::ErrorNorms nearest{std::numeric_limits<double>::infinity(), 0.0};
  for (const Pose& G : m.goal_twins) {
    const control::ErrorNorms e = control::ErrorNormsOf(G.inverse() * m.result.X_CsC_final);
    if (e.rotation_rad + e.translation_m < nearest.rotation_rad + nearest.translation_m) {
      nearest = e;
    }
  }
  (*j)["twin_final_translation_error_m"] = nearest.translation_m;
  (*j)["twin_final_rotation_error_rad"] = nearest.rotation_rad;
}

// The visibility strategy's measures (control/visibility.h; RunResult), when one ran.
void AddVisibilityFields(const control::RunResult& r, nlohmann::ordered_json* j) {
  (*j)["visibility"] = NameOf(r.visibility);
  (*j)["min_border_px"] = r.min_border_px;
  (*j)["visibility_active_fraction"] =
      r.ticks > 0 ? static_cast<double>(r.visibility_active_ticks) / r.ticks : 0.0;
  (*j)["visibility_infeasible"] = r.visibility_infeasible;
  (*j)["path_length_m"] = r.path_length_m;
  (*j)["rotation_path_rad"] = r.rotation_path_rad;
  (*j)["rotation_excursion_rad"] = r.rotation_excursion_rad;
  if (r.convergence_time_translation_s >= 0.0)
    (*j)["convergence_time_translation_s"] = r.convergence_time_translation_s;
  if (r.convergence_time_rotation_s >= 0.0)
    (*j)["convergence_time_rotation_s"] = r.convergence_time_rotation_s;
}

}  // namespace

nlohmann::ordered_json ModeJson(const control::ModeRun& m, bool has_estimates) {
  nlohmann::ordered_json j;
  j["duty_v"] = m.duty_v;
  j["duty_w"] = m.duty_w;
  j["n_ticks"] = m.result.ticks;
  j["epsilon_table"] = m.ripple_table.epsilon;
  j["delta_table"] = m.ripple_table.delta;
  j["epsilon_literal"] = m.ripple_literal.epsilon;
  j["delta_literal"] = m.ripple_literal.delta;
  const control::ErrorNorms e = control::ErrorNormsOf(m.result.X_CsC_final);
  j["final_translation_error_m"] = e.translation_m;
  j["final_rotation_error_rad"] = e.rotation_rad;
  // Absent when the run did not end converged (its status says how it ended): never null.
  if (m.result.convergence_time_s >= 0.0) j["convergence_time_s"] = m.result.convergence_time_s;
  j["status"] = NameOf(m.result.status);
  if (!m.result.message.empty()) j["status_message"] = m.result.message;
  j["frames"] = m.result.frames;
  j["frames_invalid"] = m.result.frames_invalid;
  j["first_turn"] = m.result.first_turn;
  if (!m.goal_twins.empty()) AddTwinFields(m, &j);
  if (m.result.visibility != control::Visibility::kNone) AddVisibilityFields(m.result, &j);
  if (m.result.camera_band_rms_v >= 0.0) {
    j["camera_band_rms_v"] = m.result.camera_band_rms_v;
    j["camera_band_rms_w"] = m.result.camera_band_rms_w;
  }
  if (has_estimates) {
    j["epsilon_table_estimated"] = m.ripple_table_estimated.epsilon;
    j["delta_table_estimated"] = m.ripple_table_estimated.delta;
    j["epsilon_literal_estimated"] = m.ripple_literal_estimated.epsilon;
    j["delta_literal_estimated"] = m.ripple_literal_estimated.delta;
    j["epsilon_table_vs_ideal_gain"] = m.ripple_table_vs_ideal.epsilon;
    j["delta_table_vs_ideal_gain"] = m.ripple_table_vs_ideal.delta;
    j["epsilon_literal_vs_ideal_gain"] = m.ripple_literal_vs_ideal.epsilon;
    j["delta_literal_vs_ideal_gain"] = m.ripple_literal_vs_ideal.delta;
  }
  for (const auto& [name, value] : m.result.plant_summary) {
    // A field without a value (a channel that never converged) is left out, never null.
    const bool undefined = !std::isfinite(value) ||
                           (name.find("convergence_time") != std::string::npos && value < 0.0);
    if (!undefined) j[name] = value;
  }
  return j;
}

namespace {

nlohmann::ordered_json PoseJson(const Pose& X) {
  const Eigen::Vector3d t = X.translation(), tu = X.ThetaU();
  return {t.x(), t.y(), t.z(), tu.x(), tu.y(), tu.z()};
}

nlohmann::ordered_json JointJson(const robot::JointSpec& j) {
  nlohmann::ordered_json o;
  o["name"] = j.name;
  o["type"] = NameOf(j.dh.type);
  o["limits"] = {j.dh.lower, j.dh.upper};
  o["max_speed"] = j.max_speed;
  o["max_torque"] = j.max_torque;
  o["armature"] = j.armature;
  o["drive"] = {{"bandwidth_hz", j.drive.bandwidth_hz}, {"damping_ratio", j.drive.damping_ratio}};
  o["friction"] = {{"coulomb", j.friction.coulomb},
                   {"breakaway", j.friction.breakaway},
                   {"viscous", j.friction.viscous},
                   {"stribeck_velocity", j.friction.stribeck_velocity}};
  if (j.elastic.Elastic()) {
    o["elastic"] = {{"stiffness", j.elastic.stiffness},
                    {"damping", j.elastic.damping},
                    {"motor_inertia", j.elastic.motor_inertia}};
  }
  return o;
}

}  // namespace

nlohmann::ordered_json RobotJson(const RobotSection& r, const Pose& X0) {
  const robot::ArmDescription d = DescriptionFor(r);
  nlohmann::ordered_json j;
  j["model"] = d.name;
  j["model_file"] = r.model_path;
  j["dof"] = d.joints.size();
  j["X_EC"] = PoseJson(r.CameraMount());
  j["camera_at_flange"] = r.camera_at_flange;
  std::vector<robot::DhJoint> dh;
  for (const robot::JointSpec& s : d.joints) dh.push_back(s.dh);
  const Pose X_BE_home = robot::DhChain(dh, d.X_B0).Fk(d.home);
  const std::optional<Pose>& X_CsB = r.plant.X_CsB;
  j["base_placement"] = X_CsB ? "given" : "home_mid_motion";
  j["base_X_CsB"] = PoseJson(X_CsB ? *X_CsB : DefaultBasePlacement(X_BE_home, r.CameraMount(), X0));
  j["physics_step"] = d.physics_step;
  j["drive"] = NameOf(r.plant.arm.drive);
  if (r.plant.arm.drive == robot::DriveMode::kSpeedj) {  // (only then: other runs unchanged)
    const robot::SpeedjOptions& sj = r.plant.arm.speedj;
    j["speedj"] = {{"acceleration", sj.acceleration},
                   {"latency_cycles", sj.latency_cycles},
                   {"missed_cycle_probability", sj.missed_cycle_probability},
                   {"seed", sj.seed},
                   {"cycle_s", sj.cycle}};
  }
  j["friction_scale"] = r.plant.arm.friction_scale;
  if (r.plant.arm.friction_model == robot::FrictionModel::kLugre) {  // (only then, as above)
    const robot::LugreOptions& l = r.plant.arm.lugre;
    j["friction_model"] = NameOf(r.plant.arm.friction_model);
    j["lugre"] = {{"presliding_angle", l.presliding_angle},
                  {"presliding_travel", l.presliding_travel},
                  {"damping_ratio", l.damping_ratio}};
  }
  if (r.elastic_joints) {  // (only then: other runs unchanged)
    j["elastic_joints"] = true;
    j["stiffness_scale"] = r.stiffness_scale;
  }
  const robot::EncoderOptions& e = r.plant.arm.encoder;
  if (e.Quantized()) {  // (only then: other runs unchanged)
    j["encoder"] = {{"counts_per_rev", e.counts_per_rev},
                    {"linear_resolution", e.linear_resolution},
                    {"velocity_filter_hz", e.velocity_filter_hz},
                    {"in_loop", e.in_loop},
                    {"hunting_window_s", r.plant.hunting_window}};
  }
  j["jacobian_refresh"] = NameOf(r.plant.jacobian_refresh);
  j["gravity_compensation"] = NameOf(r.plant.arm.gravity_compensation);
  j["singular_sigma"] = r.plant.singular_sigma;
  nlohmann::ordered_json joints = nlohmann::ordered_json::array();
  for (const robot::JointSpec& s : d.joints) joints.push_back(JointJson(s));
  j["joints"] = joints;
  return j;
}

}  // namespace pulsevs::sim
