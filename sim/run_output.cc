#include "sim/run_output.h"

#include "control/pbvs.h"
#include "core/camera.h"
#include "io/file.h"
#include "io/yaml_util.h"
#include "io/text.h"

namespace pulsevs::sim {

std::vector<Eigen::Vector3d> PointsInDesiredFrame(const control::ExperimentOptions& o) {
  std::vector<Eigen::Vector3d> out;
  const Pose X_CsT = o.X_CsT();
  for (const Eigen::Vector3d& p : o.PointsT()) out.push_back(X_CsT * p);
  return out;
}

TraceWriter::TraceWriter(std::vector<Eigen::Vector3d> points_Cs, StatusNamer status_name)
    : points_Cs_(std::move(points_Cs)), status_name_(status_name) {
  csv_ = "t,tx,ty,tz,rx,ry,rz,vx,vy,vz,wx,wy,wz,gain_v,gain_w,px,py";
  for (std::size_t i = 0; i < points_Cs_.size(); ++i) {
    csv_ += ",x" + std::to_string(i) + ",y" + std::to_string(i);
  }
  if (status_name_) csv_ += ",est_tx,est_ty,est_tz,est_rx,est_ry,est_rz,px_est,py_est,vision_status";
  csv_ += "\n";
}

void TraceWriter::OnTick(const control::TickRecord& r) {
  const Eigen::Vector3d& t = r.X_CsC.translation();
  const Eigen::Vector3d tu = r.X_CsC.ThetaU();
  const Eigen::Vector2d p = control::FeatureCentre(r.X_CsC, points_Cs_);
  std::string row = io::Num(r.t);
  auto add = [&row](double v) {
    row += ',';
    row += io::Num(v);
  };
  for (int k = 0; k < 3; ++k) add(t[k]);
  for (int k = 0; k < 3; ++k) add(tu[k]);
  for (int k = 0; k < 3; ++k) add(r.v[k]);
  for (int k = 0; k < 3; ++k) add(r.w[k]);
  add(r.gain_v);
  add(r.gain_w);
  add(p.x());
  add(p.y());
  const Pose X_CCs = r.X_CsC.inverse();
  for (const Eigen::Vector3d& P : points_Cs_) {
    const Eigen::Vector2d xy = ProjectNormalized(X_CCs * P);
    add(xy.x());
    add(xy.y());
  }
  if (status_name_) {
    if (r.has_estimate) {
      const Eigen::Vector3d et = r.X_CsC_estimate.translation(), eu = r.X_CsC_estimate.ThetaU();
      for (int k = 0; k < 3; ++k) add(et[k]);
      for (int k = 0; k < 3; ++k) add(eu[k]);
      const Eigen::Vector2d pe = control::FeatureCentre(r.X_CsC_estimate, points_Cs_);
      add(pe.x());
      add(pe.y());
    } else {
      row += ",,,,,,,,";
    }
    row += ',';
    row += r.measurement ? status_name_(r.measurement->status) : "none";
  }
  row += '\n';
  csv_ += row;
}

TraceSet::TraceSet(const control::ExperimentOptions& o, StatusNamer status_name)
    : points_Cs_(PointsInDesiredFrame(o)), status_name_(status_name) {}

control::TickObserver* TraceSet::For(control::Modulation m) {
  auto& w = writers_[control::ToString(m)];
  w = std::make_unique<TraceWriter>(points_Cs_, status_name_);
  return w.get();
}

void TraceSet::WriteAll(const std::string& dir) const {
  for (const auto& [mode, w] : writers_) {
    io::WriteFileAtomic(dir + "/trace_" + mode + ".csv", w->csv());
  }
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
  in["quantization"] = control::ToString(o.quantization);
  in["duty_v_override"] = o.duty_v;
  in["duty_w_override"] = o.duty_w;
  in["pose_refresh"] = control::ToString(o.refresh);
  in["latency_frames"] = o.latency_frames;
  in["lost_policy"] = control::ToString(o.lost);
  in["max_time_s"] = o.max_time_s;
  in["stop_on_converge"] = o.stop_on_converge;
  in["converge_threshold"] = o.ConvergeThreshold();
  nlohmann::ordered_json modes = nlohmann::ordered_json::array();
  for (control::Modulation m : o.modes) modes.push_back(control::ToString(m));
  in["modes"] = modes;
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
  if (m.result.convergence_time_s >= 0.0) {
    j["convergence_time_s"] = m.result.convergence_time_s;
  } else {
    j["convergence_time_s"] = nullptr;
  }
  j["status"] = control::ToString(m.result.status);
  if (!m.result.message.empty()) j["status_message"] = m.result.message;
  j["frames"] = m.result.frames;
  j["frames_invalid"] = m.result.frames_invalid;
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
  return j;
}

}  // namespace pulsevs::sim
