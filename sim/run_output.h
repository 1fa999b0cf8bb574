#pragma once
// Outputs of `pulsevs run`: per-mode traces (one CSV row per control tick) and the JSON
// summary blocks.
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "control/experiment.h"
#include "sim/scenario.h"

namespace pulsevs::sim {

// Collects trace_<mode>.csv rows:
//   t,tx,ty,tz,rx,ry,rz,vx,vy,vz,wx,wy,wz,gain_v,gain_w,px,py,x0,y0,x1,y1,...
// (tx..rz): true X_C*C (θu in rad); (vx..wz): applied camera twist in C, mean over the
// tick [t, t + Ts); gains: mean over the tick; (px, py): centre of the features in the
// normalized image plane; (xi, yi): each feature point there.
// With a status namer (the loop through images) the rows go on with
//   est_tx,est_ty,est_tz,est_rx,est_ry,est_rz,px_est,py_est,vision_status
// : the estimate the command at t was computed from (empty before the first one), its
// centre, and the status of the latest frame ("none" before the first).
using StatusNamer = const char* (*)(int);
class TraceWriter final : public control::TickObserver {
 public:
  TraceWriter(std::vector<Eigen::Vector3d> points_Cs, StatusNamer status_name = nullptr);
  void OnTick(const control::TickRecord& r) override;
  const std::string& csv() const { return csv_; }

 private:
  std::vector<Eigen::Vector3d> points_Cs_;
  StatusNamer status_name_;
  std::string csv_;
};

class TraceSet {
 public:
  explicit TraceSet(const control::ExperimentOptions& o, StatusNamer status_name = nullptr);
  control::TickObserver* For(control::Modulation m);
  // Writes DIR/trace_<mode>.csv for every mode seen (atomically, one file at a time).
  void WriteAll(const std::string& dir) const;

 private:
  std::vector<Eigen::Vector3d> points_Cs_;
  StatusNamer status_name_;
  std::map<std::string, std::unique_ptr<TraceWriter>> writers_;
};

std::vector<Eigen::Vector3d> PointsInDesiredFrame(const control::ExperimentOptions& o);
nlohmann::ordered_json SummaryInputs(const ScenarioFile& sc, const Pose& X0);
nlohmann::ordered_json TuningJson(const control::GainTuning& g);
nlohmann::ordered_json ModeJson(const control::ModeRun& m, bool has_estimates);

}  // namespace pulsevs::sim
