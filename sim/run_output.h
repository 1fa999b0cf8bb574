#pragma once
// Outputs of `pulsevs run`: per-mode traces (one CSV row per control tick) and the JSON
// summary blocks.
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "control/experiment.h"
#include "io/file.h"
#include "io/numeric_table.h"
#include "sim/scenario.h"

namespace pulsevs::sim {

// Collects trace_<mode>.csv rows:
//   t,tx,ty,tz,rx,ry,rz,vx,vy,vz,wx,wy,wz,gain_v,gain_w,px,py,x0,y0,x1,y1,...
// (tx..rz): true X_C*C (θu in rad); (vx..wz): applied camera twist in C, mean over the
// tick [t, t + Ts); gains: mean over the tick; (px, py): centre of the features in the
// normalized image plane; (xi, yi): each feature point there.
// With status names (the loop through images: each frame status's name at its code) the rows
// go on with
//   est_tx,est_ty,est_tz,est_rx,est_ry,est_rz,px_est,py_est,vision_status
// : the estimate the command at t was computed from (empty before the first one), its
// centre, and the status of the latest frame ("none" before the first). Then the plant's
// columns, if any (a robot: q_1..q_n,qd_1..qd_n,qd_cmd_1..qd_cmd_n,tau_1..tau_n).
// The rows are kept as numbers (io::NumericTable: a trace of any length costs bounded memory)
// and formatted once, when written; table() hands them over as they are (the Python module).
class TraceWriter final : public control::TickObserver {
 public:
  TraceWriter(std::vector<Eigen::Vector3d> points_Cs, std::vector<std::string> status_names = {},
              const std::vector<std::string>& plant_columns = {});
  void OnTick(const control::TickRecord& r) override;
  // Writes the CSV to `path` atomically.
  void WriteTo(const std::string& path);
  io::NumericTable& table() { return table_; }

 private:
  std::vector<Eigen::Vector3d> points_Cs_;
  bool vision_columns_;
  double no_measurement_;  // the status column's code for "none"
  io::NumericTable table_;
  std::vector<double> row_;
};

class TraceSet {
 public:
  explicit TraceSet(const control::ExperimentOptions& o, std::vector<std::string> status_names = {},
                    std::vector<std::string> plant_columns = {});
  control::TickObserver* For(control::Modulation m);
  // Writes DIR/trace_<mode>.csv for every mode seen (atomically, one file at a time).
  void WriteAll(const std::string& dir) const;
  // The trace of `mode` (its name), or null if it was not run.
  TraceWriter* Find(const std::string& mode) const;
  // The modes traced, by name (a run through images traces its ideal reference gain run too).
  std::vector<std::string> Modes() const;

 private:
  std::vector<Eigen::Vector3d> points_Cs_;
  std::vector<std::string> status_names_;
  std::vector<std::string> plant_columns_;
  std::map<std::string, std::unique_ptr<TraceWriter>> writers_;
};

std::vector<Eigen::Vector3d> PointsInDesiredFrame(const control::ExperimentOptions& o);
// With a robot section, inputs.robot (RobotJson).
nlohmann::ordered_json SummaryInputs(const ScenarioFile& sc, const Pose& X0);
nlohmann::ordered_json TuningJson(const control::GainTuning& g);
// Today's fields, then the run's plant summary (RunResult::plant_summary: a robot's fields and
// the free-flying comparison, run_scenario.h), non-finite or negative convergence times as
// null.
nlohmann::ordered_json ModeJson(const control::ModeRun& m, bool has_estimates);
// The robot as run: model, joints and their drive and friction parameters, X_EC as
// [tx, ty, tz, rx, ry, rz], base placement, physics step, plant options.
nlohmann::ordered_json RobotJson(const RobotSection& r, const Pose& X0);

}  // namespace pulsevs::sim
