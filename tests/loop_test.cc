// The closed loop through rendered images (sim/run_scenario.h, sim/vision_loop.h).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "control/pbvs.h"
#include "core/error.h"
#include "io/file.h"
#include "io/png_io.h"
#include "io/target_io.h"
#include "sim/run_output.h"
#include "sim/run_scenario.h"
#include "tests/test_util.h"

namespace pulsevs::sim {
namespace {

namespace fs = std::filesystem;

// A mode's frames read back from the rows the run kept for frames_<mode>.csv (the numbers
// its cells are formatted from).
std::vector<FrameRecord> FramesOf(const RunOutcome& r, const std::string& mode) {
  std::vector<FrameRecord> out;
  r.frames.at(mode)->ForEachRow([&out](const double* c) {
    FrameRecord f;
    f.index = static_cast<int>(c[0]);
    f.t = c[1];
    f.status = static_cast<FrameStatus>(static_cast<int>(c[2]));
    f.in_view = c[3] == 1.0;
    f.features_detected = static_cast<int>(c[4]);
    f.rms_reprojection_px = c[5];
    f.X_CsC_true = Pose::FromTranslationThetaU({c[6], c[7], c[8]}, {c[9], c[10], c[11]});
    if (f.HasEstimate()) {
      f.X_CsC_estimate = Pose::FromTranslationThetaU({c[12], c[13], c[14]}, {c[15], c[16], c[17]});
    }
    out.push_back(f);
  });
  return out;
}

fs::path TempDir() { return test::TempDir("loop_test"); }

ScenarioFile VisionScenario(control::PaperCase c, std::vector<control::Modulation> modes) {
  ScenarioFile sc = PaperScenario();
  sc.paper_case = c;
  sc.options.modes = std::move(modes);
  sc.vision = VisionSection{};
  return sc;
}

// Runs a scenario; `traces` keeps the per-frame logs (RunOutcome::frames).
RunOutcome RunCase(const ScenarioFile& sc, bool traces, const std::string& out = "out") {
  RunRequest req;
  req.scenario = sc;
  req.out_dir = (TempDir() / out).string();
  req.traces = traces;
  return RunScenario(req);
}
RunOutcome RunQuiet(const ScenarioFile& sc) { return RunCase(sc, false); }

void ExpectFiniteOutputs(const RunOutcome& r) {
  for (const control::ModeRun& m : r.experiment.runs) {
    EXPECT_TRUE(m.result.X_CsC_final.translation().allFinite());
    EXPECT_TRUE(std::isfinite(m.ripple_table.epsilon));
    EXPECT_TRUE(std::isfinite(m.ripple_table_estimated.epsilon));
    EXPECT_TRUE(std::isfinite(m.ripple_table_vs_ideal.epsilon));
  }
  // What the run writes (trace_<mode>.csv with traces, frames_<mode>.csv) holds no NaN or
  // infinity: a frame without a pose leaves its estimate fields empty.
  static int calls = 0;
  const fs::path dir = TempDir() / ("written_" + std::to_string(++calls));
  fs::create_directories(dir);
  r.WriteFiles(dir.string());
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string text = test::ReadFile(e.path().string());
    EXPECT_EQ(text.find("nan"), std::string::npos) << e.path();
    EXPECT_EQ(text.find("inf"), std::string::npos) << e.path();
    ++files;
  }
  EXPECT_EQ(files == 0, r.frames.empty() && !r.traces) << dir;
}

// An exposing camera: the frame delivered at t was exposed over [t − offset − T, t − offset];
// its measurement carries the mid-window instant, the frame log's true pose is the pose then,
// and the estimate is of that pose (not of the pose at t, 3 mm away).
TEST(Loop, AnExposedFrameMeasuresThePoseAtMidExposure) {
  VisionLoopOptions o;
  o.formation.exposure_time_s = 0.010;
  o.exposure_offset_s = 0.004;
  o.formation.blur_sigma_px = 0.5;
  const io::TargetAsset asset = io::LoadTarget("paper-dots");
  const Pose X_CsT(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0, 0.5));
  VisionLoop loop(asset, PinholeCamera::Default640x480(), X_CsT, o);
  loop.Reset(1, "exposed");
  // The camera moves at 0.2 m/s along x of C (constant body twist), recorded every 2 ms.
  const Eigen::Vector3d v(0.2, 0.05, 0.0), w(0.0, 0.0, 0.3);
  const Pose X0(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.01, -0.005, 0.0));
  auto X_at = [&](double t) { return X0 * Pose::Exp(v, w, t); };
  for (int k = 0; k <= 50; ++k) loop.Moved(0.002 * k, X_at(0.002 * k));
  const double t = 0.1;
  const control::Measurement m = loop.Measure(t, X_at(t));
  const double t_mid = t - 0.004 - 0.005;
  EXPECT_NEAR(m.t_capture, t_mid, 1e-15);
  ASSERT_TRUE(m.valid);
  const FrameRecord& f = loop.frames().back();
  EXPECT_LT((f.X_CsC_true.translation() - X_at(t_mid).translation()).norm(), 1e-12);
  EXPECT_LT((f.X_CsC_true.inverse() * X_at(t_mid)).ThetaU().norm(), 1e-12);
  const double err_mid = (m.X_CsC.translation() - X_at(t_mid).translation()).norm();
  const double err_end = (m.X_CsC.translation() - X_at(t).translation()).norm();
  EXPECT_LT(err_mid, 0.3e-3) << "m";
  EXPECT_GT(err_end, 1.5e-3) << "m";
  // Between recorded instants the pose is the geodesic: exact for a constant body twist.
  EXPECT_LT((loop.TruePoseAt(0.0123).translation() - X_at(0.0123).translation()).norm(), 1e-12);
}

// The true motion of a camera carried by the arm reaches the exposure the same way (the
// servo loop reports every piece of whatever plant it drives): each frame's true pose is
// the arm's pose at the frame's mid-exposure, read here from the per-tick trace.
TEST(Loop, AnArmCarriedCameraIsExposedAlongTheArmsMotion) {
  const std::string yaml =
      "initial: {paper_case: [10, 10, 100]}\nmodes: [pwm]\nrun: {max_time_s: 1}\n"
      "robot: {model: ur5e, physics_step: 0.0005}\n"
      "vision: {exposure_time_s: 0.008, exposure_offset_s: 0.003, dump_images_every: 0}\n";
  const std::string path = test::WriteFile(TempDir(), "arm_exposed.yaml", yaml);
  const RunOutcome r = RunCase(LoadScenario(path), true, "arm_exposed");
  const fs::path dir = TempDir() / "arm_exposed_files";
  fs::create_directories(dir);
  r.WriteFiles(dir.string());
  std::ifstream in(dir / "trace_pwm.csv");
  std::string line;
  std::getline(in, line);
  std::vector<double> ts;
  std::vector<Pose> poses;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    double v[7];
    char comma;
    for (int i = 0; i < 7; ++i) ss >> v[i] >> comma;
    ts.push_back(v[0]);
    poses.push_back(Pose::FromTranslationThetaU({v[1], v[2], v[3]}, {v[4], v[5], v[6]}));
  }
  const std::vector<FrameRecord> frames = FramesOf(r, "pwm");
  ASSERT_GT(frames.size(), 10u);
  double worst = 0.0, moved = 0.0;
  for (const FrameRecord& f : frames) {
    const double t_mid = f.t - 0.003 - 0.004;
    if (t_mid <= 0.0) continue;
    const std::size_t k = static_cast<std::size_t>(t_mid / 0.002);
    const double a = (t_mid - ts[k]) / (ts[k + 1] - ts[k]);
    const Vector6d xi = (poses[k].inverse() * poses[k + 1]).Log();
    const Pose X = poses[k] * Pose::Exp(a * xi.head<3>(), a * xi.tail<3>(), 1.0);
    worst = std::max(worst, (f.X_CsC_true.translation() - X.translation()).norm());
    const std::size_t now = static_cast<std::size_t>(std::lround(f.t / 0.002));
    moved = std::max(moved, (poses[now].translation() - X.translation()).norm());
  }
  EXPECT_LT(worst, 2e-6) << "m";
  EXPECT_GT(moved, 2e-5) << "m: the mid-exposure pose is not the frame instant's";
}

TEST(Loop, ShortPaperCaseConvergesWithVisionInTheLoop) {
  ScenarioFile sc =
      VisionScenario({10, 10, 30}, {control::Modulation::kGain, control::Modulation::kPfm});
  sc.vision->loop.formation.noise_sigma = 2.0;
  const RunOutcome r = RunQuiet(sc);
  ASSERT_TRUE(r.experiment.has_estimates);
  for (const control::ModeRun& m : r.experiment.runs) {
    EXPECT_EQ(m.result.status, control::RunStatus::kConverged) << NameOf(m.mode);
    EXPECT_EQ(m.result.frames_invalid, 0);
    EXPECT_GT(m.result.frames, 150);
  }
  ExpectFiniteOutputs(r);
  EXPECT_TRUE(r.field_of_view_note.empty());
  EXPECT_FALSE(r.gl_renderer.empty());
}

TEST(Loop, NoiseFreeEveryTickRefreshStaysCloseToTheIdealRun) {
  // With no image noise and the pose refreshed every tick, the only difference to the
  // ideal run is the estimator's bias on noise-free renders. Documented bound: the true
  // feature centre stays within 2e-4 (0.16 px at fx = 800) of the ideal run's.
  ScenarioFile sc = VisionScenario({10, 10, 30}, {control::Modulation::kGain});
  sc.options.refresh = control::PoseRefresh::kEveryTick;
  sc.options.max_time_s = 1.0;
  const RunOutcome r = RunQuiet(sc);
  const control::ModeRun& g = r.experiment.runs[0];
  EXPECT_EQ(g.result.frames, 500);
  EXPECT_EQ(g.result.frames_invalid, 0);
  EXPECT_LT(g.ripple_literal_vs_ideal.delta, 2e-4);
  EXPECT_GT(g.ripple_literal_vs_ideal.delta, 0.0);  // it really went through images
}

TEST(Loop, SameSeedSameResultsDifferentSeedDifferentNoise) {
  ScenarioFile sc = VisionScenario({10, 10, 30}, {control::Modulation::kGain});
  sc.options.max_time_s = 0.4;
  sc.vision->loop.formation.noise_sigma = 3.0;
  const RunOutcome a = RunQuiet(sc), b = RunQuiet(sc);
  sc.vision->loop.seed = 2;
  const RunOutcome c = RunQuiet(sc);
  const Pose& pa = a.experiment.runs[0].result.X_CsC_final;
  const Pose& pb = b.experiment.runs[0].result.X_CsC_final;
  const Pose& pc = c.experiment.runs[0].result.X_CsC_final;
  EXPECT_EQ(pa.translation(), pb.translation());  // bit for bit
  EXPECT_NE(pa.translation(), pc.translation());
}

double Field(const RunOutcome& r, const std::string& mode, const std::string& key) {
  for (const auto& [k, v] : r.camera_summary.at(mode)) {
    if (k == key) return v;
  }
  ADD_FAILURE() << "no summary field " << key;
  return std::nan("");
}

// vision.filter: ekf through images, frames two frames late and some dropped: the filter's
// error is a fraction of the single frame's (400 frames averaged through the known motion) and
// close to its posterior CRB; the frames log carries both covariances on every row.
TEST(Loop, TheFilterAveragesFramesThroughTheKnownMotion) {
  ScenarioFile sc = VisionScenario({10, 10, 30}, {control::Modulation::kGain});
  sc.options.max_time_s = 4.0;
  sc.options.latency_frames = 2;
  sc.vision->loop.formation.noise_sigma = 8.0;
  sc.vision->loop.drop_probability = 0.1;
  sc.vision->loop.filter = FilterKind::kEkf;
  const RunOutcome r = RunCase(sc, true, "ekf");
  const control::ModeRun& m = r.experiment.runs[0];
  EXPECT_EQ(m.result.frames, 100);
  EXPECT_GT(m.result.frames_invalid, 0);
  EXPECT_EQ(Field(r, "gain", "filter_too_old"), 0.0);
  EXPECT_EQ(Field(r, "gain", "filter_gated"), 0.0);
  // Every valid frame corrects (the first initialises) but the last two, still in flight.
  const int valid = m.result.frames - m.result.frames_invalid;
  EXPECT_LE(Field(r, "gain", "filter_corrections") + 1, valid);
  EXPECT_GE(Field(r, "gain", "filter_corrections") + 1, valid - 2);
  EXPECT_LT(Field(r, "gain", "filter_error_rms_m"), 0.4 * Field(r, "gain", "pose_error_rms_m"));
  EXPECT_LT(Field(r, "gain", "filter_error_rms_rad"), 0.4 * Field(r, "gain", "pose_error_rms_rad"));
  // One run's errors are strongly correlated over its frames: a loose band about the bound.
  for (const char* axis : {"_m", "_rad"}) {
    const double ratio = Field(r, "gain", std::string("filter_error_rms") + axis) /
                         Field(r, "gain", std::string("filter_pcrb_rms") + axis);
    EXPECT_GT(ratio, 0.5) << axis;
    EXPECT_LT(ratio, 2.0) << axis;
  }
  const std::string dir = (TempDir() / "ekf_written").string();
  fs::create_directories(dir);
  r.WriteFiles(dir);
  std::istringstream csv(test::ReadFile(dir + "/frames_gain.csv"));
  std::string line;
  std::getline(csv, line);
  const auto cells = [](const std::string& l) { return std::count(l.begin(), l.end(), ',') + 1; };
  EXPECT_EQ(cells(line), 18 + 21 + 7 + 21);
  // The NEES read from the rows (first order in the pose columns' parametrisation) is the
  // summary's (exact, in the body frame).
  int rows = 0, filtered = 0;
  double nees = 0.0;
  while (std::getline(csv, line)) {
    EXPECT_EQ(cells(line), 18 + 21 + 7 + 21) << line;
    ++rows;
    std::vector<std::string> c;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) c.push_back(cell);
    if (c.size() < 67 || c[40].empty()) continue;  // no filter estimate
    const auto num = [&](int i) { return std::stod(c[i]); };
    const Eigen::Vector3d t(num(6), num(7), num(8)), u(num(9), num(10), num(11));
    const Eigen::Vector3d ft(num(40), num(41), num(42)), fu(num(43), num(44), num(45));
    vision::Matrix6d P;
    for (int i = 0, k = 46; i < 6; ++i) {
      for (int j = i; j < 6; ++j, ++k) P(i, j) = P(j, i) = num(k);
    }
    Vector6d e;
    e << t - ft, ThetaUFromRotation(RotationFromThetaU(u) * RotationFromThetaU(fu).transpose());
    nees += e.dot(P.ldlt().solve(e));
    ++filtered;
  }
  EXPECT_EQ(rows, 100);
  EXPECT_EQ(filtered, Field(r, "gain", "filter_frames"));
  EXPECT_NEAR(nees / filtered, Field(r, "gain", "filter_nees_mean"),
              0.01 * Field(r, "gain", "filter_nees_mean"));
  ExpectFiniteOutputs(r);
}

// The free-flying camera senses its pose exactly: predicting from it is predicting from the
// commands, to round-off.
TEST(Loop, TheFilterPredictsAlikeFromCommandsAndFromTheFreeFlyingCamerasSensing) {
  ScenarioFile sc = VisionScenario({10, 10, 30}, {control::Modulation::kPwm});
  sc.options.max_time_s = 1.0;
  sc.options.refresh = control::PoseRefresh::kPredict;
  sc.vision->loop.filter = FilterKind::kEkf;
  const RunOutcome a = RunQuiet(sc);
  sc.vision->loop.ekf.motion = vision::FilterMotion::kSensed;
  const RunOutcome b = RunQuiet(sc);
  for (std::size_t i = 0; i < a.experiment.runs.size(); ++i) {
    const Pose& pa = a.experiment.runs[i].result.X_CsC_final;
    const Pose& pb = b.experiment.runs[i].result.X_CsC_final;
    EXPECT_LT((pa.inverse() * pb).Log().norm(), 1e-9);
  }
}

TEST(Loop, DroppedFramesAreRecordedAndTheRunEndsWithAStatus) {
  ScenarioFile sc = VisionScenario({10, 10, 30}, {control::Modulation::kGain});
  sc.vision->loop.drop_probability = 0.3;
  const RunOutcome r = RunCase(sc, true, "drops");
  const control::ModeRun& g = r.experiment.runs[0];
  const double rate = static_cast<double>(g.result.frames_invalid) / g.result.frames;
  EXPECT_NEAR(rate, 0.3, 0.08);
  EXPECT_EQ(g.result.status, control::RunStatus::kConverged);  // documented: hold the last estimate
  int dropped = 0;
  for (const FrameRecord& f : FramesOf(r, "gain")) dropped += f.status == FrameStatus::kDropped;
  EXPECT_EQ(dropped, g.result.frames_invalid);
  ExpectFiniteOutputs(r);
  // With the stop policy the first dropped frame ends the run.
  sc.options.lost = control::LostPolicy::kStop;
  const RunOutcome s = RunQuiet(sc);
  EXPECT_EQ(s.experiment.runs[0].result.status, control::RunStatus::kFeaturesLost);
}

TEST(Loop, LeavingTheFieldOfViewIsReported) {
  // (10, 10, 180) with a narrow camera (fx = 1400 px at 640x480): the half-turn swings the
  // target out of view. With the hold policy the run goes on and reports the lost frames;
  // with the stop policy it ends as features_lost.
  const fs::path cam = TempDir() / "narrow.yaml";
  std::ofstream(cam) << "image_width: 640\nimage_height: 480\ncamera_matrix: {rows: 3, cols: 3, "
                        "data: [1400, 0, 319.5, 0, 1400, 239.5, 0, 0, 1]}\n"
                        "distortion_model: plumb_bob\n";
  ScenarioFile sc = VisionScenario({10, 10, 180}, {control::Modulation::kGain});
  sc.vision->camera = cam.string();
  sc.options.max_time_s = 3.0;
  const RunOutcome hold = RunQuiet(sc);
  EXPECT_FALSE(hold.field_of_view_note.empty());
  EXPECT_GT(hold.frames_out_of_view.at("gain"), 10);
  EXPECT_GT(hold.experiment.runs[0].result.frames_invalid, 10);
  ExpectFiniteOutputs(hold);
  sc.options.lost = control::LostPolicy::kStop;
  const RunOutcome stop = RunQuiet(sc);
  EXPECT_EQ(stop.experiment.runs[0].result.status, control::RunStatus::kFeaturesLost);
  EXPECT_FALSE(stop.experiment.runs[0].result.message.empty());
  EXPECT_LT(stop.experiment.runs[0].result.ticks, 1500);
}

// A copy of paper-dots with disc 2 painted over in the texture.
std::string OccludedPaperDots() {
  const io::TargetAsset src = io::LoadTarget("paper-dots");
  const fs::path dir = TempDir() / "occluded-dots";
  fs::create_directories(dir);
  fs::copy_file(fs::path(src.dir) / "plate.obj", dir / "plate.obj",
                fs::copy_options::overwrite_existing);
  // The disc is painted out of the texture, so the copy is drawn through it.
  std::string yaml = io::ReadRegularFile(src.yaml_path);
  const std::size_t at = yaml.find("print: discs");
  EXPECT_NE(at, std::string::npos);
  if (at != std::string::npos) yaml.replace(at, 12, "print: texture");
  io::WriteFileAtomic((dir / "target.yaml").string(), yaml);
  Image8 img = io::ReadPngGray(src.texture_path);
  cv::Mat tex(img.height, img.width, CV_8UC1, img.data.data());
  const TargetFeature& d = src.target.features[2];
  const double s = tex.cols / src.target.plate_width_m;  // texels per metre
  const cv::Point c(static_cast<int>((d.p_TF_T.x() + src.target.plate_width_m / 2) * s),
                    static_cast<int>((d.p_TF_T.y() + src.target.plate_height_m / 2) * s));
  cv::circle(tex, c, static_cast<int>(1.6 * d.radius_m * s), cv::Scalar(255), cv::FILLED);
  io::WritePng((dir / "texture.png").string(), img);
  return dir.string();
}

TEST(Loop, OneOccludedDiscEndsWithADocumentedStatus) {
  // Documented behaviour: every frame is logged with its vision status (the painted-out
  // disc is reported missing, the pose comes from the other three and the dot); frames
  // without a pose would be invalid measurements handled by the lost policy; the run ends
  // with a status, no NaN.
  ScenarioFile sc = VisionScenario({10, 10, 30}, {control::Modulation::kGain});
  sc.vision->target = OccludedPaperDots();
  sc.options.max_time_s = 2.0;
  const RunOutcome r = RunCase(sc, true, "occl");
  const control::ModeRun& g = r.experiment.runs[0];
  ASSERT_EQ(FramesOf(r, "gain").size(), static_cast<std::size_t>(g.result.frames));
  int invalid = 0;
  for (const FrameRecord& f : FramesOf(r, "gain")) {
    EXPECT_LT(f.features_detected, 4);  // the painted disc is never found
    invalid += !(f.status == FrameStatus::kOk || f.status == FrameStatus::kAmbiguous);
  }
  EXPECT_EQ(invalid, g.result.frames_invalid);
  EXPECT_TRUE(g.result.status == control::RunStatus::kConverged ||
              g.result.status == control::RunStatus::kTimeLimit);
  ExpectFiniteOutputs(r);
}

TEST(Loop, DiscOccludedAfterAcquisitionIsTrackedToConvergence) {
  // The occluder (vision.occlude) covers disc 2 from t = 1 s on: the tracked pose then comes
  // from the three remaining discs and the orientation dot, and the run converges.
  ScenarioFile sc = VisionScenario({10, 10, 30}, {control::Modulation::kGain});
  sc.vision->loop.formation.noise_sigma = 1.0;
  sc.vision->loop.occlude_feature = 2;
  sc.vision->loop.occlude_from_s = 1.0;
  const RunOutcome r = RunCase(sc, true, "occl_late");
  const control::ModeRun& g = r.experiment.runs[0];
  EXPECT_EQ(g.result.status, control::RunStatus::kConverged);
  EXPECT_EQ(g.result.frames_invalid, 0);
  int partial = 0;
  for (const FrameRecord& f : FramesOf(r, "gain")) {
    if (f.t >= 1.0) {
      EXPECT_EQ(f.features_detected, 3) << f.t;
      ++partial;
    } else {
      EXPECT_EQ(f.features_detected, 4) << f.t;
    }
  }
  EXPECT_GT(partial, 100);
  ExpectFiniteOutputs(r);
}

// Disc 2 hidden from the first frame (no prior): acquired from the three other discs and
// the orientation dot, then tracked to convergence.
TEST(Loop, OneOccludedDiscStillConverges) {
  ScenarioFile sc = VisionScenario({10, 10, 30}, {control::Modulation::kGain});
  sc.vision->target = OccludedPaperDots();
  sc.vision->loop.formation.noise_sigma = 2.0;  // the default scenario's image
  sc.vision->loop.formation.blur_sigma_px = 0.5;
  const RunOutcome r = RunCase(sc, true, "occl_cold");
  const control::ModeRun& g = r.experiment.runs[0];
  EXPECT_EQ(g.result.status, control::RunStatus::kConverged);
  EXPECT_EQ(g.result.frames_invalid, 0);  // acquired at the first frame
  // Near the desired (fronto-parallel) pose the three collinear points (two discs and the
  // dot) and the fourth disc leave the turn of the plane about the marked edge to second
  // order; the disc shapes observe it (without them the error reached 33 mm and 3.8°).
  for (const FrameRecord& f : FramesOf(r, "gain")) {
    ASSERT_EQ(f.status, FrameStatus::kOk) << "frame " << f.index;
    EXPECT_EQ(f.features_detected, 3);
    const Vector6d e = vision::PoseError(f.X_CsC_estimate, f.X_CsC_true);
    EXPECT_LT(e.head<3>().norm(), 4e-3) << "frame " << f.index;
    EXPECT_LT(e.tail<3>().norm() * 180.0 / M_PI, 0.5) << "frame " << f.index;
  }
  ExpectFiniteOutputs(r);
}

// Every shipped target through default.yaml's case (10, 10, 180) (the gain run only): each
// converges. A half-turn symmetric one (circle-grid, checkerboard: no image tells the initial
// pose from its twin, and the first frame is assigned by convention) reaches the goal's twin,
// true rotation error π, and its summary says so; the others reach the goal itself.
TEST(Loop, EveryShippedTargetConvergesThroughTheDefaultScenario) {
  const std::string assets = std::string(PULSEVS_SOURCE_DIR) + "/assets";
  int targets = 0, twins = 0;
  for (const auto& e : fs::directory_iterator(assets + "/targets")) {
    const std::string name = e.path().filename().string();
    const bool symmetric = !io::LoadTarget(name, assets).target.symmetries.empty();
    ScenarioFile sc = LoadScenario(assets + "/scenarios/default.yaml");
    sc.options.modes = {control::Modulation::kGain};
    sc.vision->target = name;
    const RunOutcome r = RunQuiet(sc);
    ASSERT_EQ(r.experiment.runs.size(), 1u);
    const control::ModeRun& m = r.experiment.runs[0];
    EXPECT_EQ(m.result.status, control::RunStatus::kConverged) << name;
    EXPECT_EQ(m.result.twin_reached, symmetric ? 1 : 0) << name;
    const control::ErrorNorms err = control::ErrorNormsOf(m.result.X_CsC_final);
    EXPECT_NEAR(err.rotation_rad, symmetric ? M_PI : 0.0, 2e-3) << name;
    EXPECT_LT(err.translation_m, 2e-3) << name;
    const nlohmann::ordered_json j = ModeJson(m, true);
    EXPECT_EQ(j.contains("converged_to_twin"), symmetric) << name;
    if (symmetric) {
      EXPECT_EQ(j["symmetric_twin"], 1) << name;
      EXPECT_EQ(j["converged_to_twin"], 1) << name;
      EXPECT_EQ(j["twin_initial_poses_X_CsC"].size(), 1u) << name;
      EXPECT_LT(j["twin_final_rotation_error_rad"].get<double>(), 2e-3) << name;
    }
    ++targets;
    twins += symmetric;
  }
  EXPECT_GE(targets, 5);
  EXPECT_EQ(twins, 2);  // circle-grid, checkerboard
}

}  // namespace
}  // namespace pulsevs::sim
