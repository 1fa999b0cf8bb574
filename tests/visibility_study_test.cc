// `pulsevs visibility` (studies/visibility_study.h): the random pose set and its seed, the
// paper cases in view, --jobs determinism of a tiny study on the ideal pose, bad studies.
#include "studies/visibility_study.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "io/text.h"
#include "sim/scenario.h"
#include "studies/table_vision.h"
#include "tests/test_util.h"

namespace {

namespace fs = std::filesystem;
namespace test = pulsevs::test;
using pulsevs::Pose;
using pulsevs::studies::RandomPoseOptions;
using pulsevs::studies::StartView;

fs::path TempDir() { return test::TempDir("visibility_study_test"); }
const auto* const kCleanUp = test::RemoveAtEnd([] { return TempDir(); });

// The paper scenario (no vision section: the ideal pose) with the default camera bounding
// the features.
const char kScenario[] =
    "name: ideal-with-camera\n"
    "control:\n"
    "  visibility_camera: default-640x480\n"
    "modes: [gain, pwm, pfm]\n";

std::string ScenarioPath() { return test::WriteFile(TempDir(), "scenario.yaml", kScenario); }

StartView View() {
  const pulsevs::sim::ScenarioFile sc = pulsevs::sim::LoadScenario(ScenarioPath());
  return pulsevs::studies::StartViewFor(sc, "test");
}

bool SamePose(const Pose& a, const Pose& b) {
  return a.rotation() == b.rotation() && a.translation() == b.translation();
}

TEST(RandomPoses, TheSameSeedGivesTheSamePosesBitForBit) {
  const StartView view = View();
  RandomPoseOptions o;
  o.count = 50;
  const std::vector<Pose> a = pulsevs::studies::DrawRandomPoses(o, view, 0.5);
  const std::vector<Pose> b = pulsevs::studies::DrawRandomPoses(o, view, 0.5);
  o.seed = 2;
  const std::vector<Pose> c = pulsevs::studies::DrawRandomPoses(o, view, 0.5);
  ASSERT_EQ(a.size(), 50u);
  ASSERT_EQ(c.size(), 50u);
  int different = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(SamePose(a[i], b[i])) << i;
    different += SamePose(a[i], c[i]) ? 0 : 1;
  }
  EXPECT_EQ(different, 50);
}

// The header's draw, computed here: the first draw of seed 1 that is in view.
Pose FirstKept(const RandomPoseOptions& o, const StartView& view, double D) {
  std::mt19937_64 e(o.seed);
  const double d2r = M_PI / 180.0;
  for (;;) {
    double u[6];
    for (double& x : u) x = static_cast<double>(e() >> 11) * 0x1.0p-53;
    const double phi = (2 * u[0] - 1) * o.max_rotation_z_deg * d2r, alpha = 2 * M_PI * u[1];
    const double tilt = u[2] * o.max_tilt_deg * d2r;
    const Eigen::Matrix3d R =
        pulsevs::RotationFromThetaU(tilt * Eigen::Vector3d(std::cos(alpha), std::sin(alpha), 0)) *
        pulsevs::RotationFromThetaU(Eigen::Vector3d(0, 0, phi));
    const Eigen::Vector3d c(0, 0, D);
    const Eigen::Vector3d delta((2 * u[3] - 1) * o.max_translation_m,
                                (2 * u[4] - 1) * o.max_translation_m,
                                (2 * u[5] - 1) * o.max_depth_m);
    const Pose X(R, c - R * c + delta);
    if (view.InView(X, o.in_view_px)) return X;
  }
}

TEST(RandomPoses, FollowTheDocumentedDrawAndStayWithinTheRangesInView) {
  const StartView view = View();
  const RandomPoseOptions o;  // the ranges: 180 deg, 60 deg, 0.2 m, 0.25 m, 20 px
  const double D = 0.5;
  const std::vector<Pose> poses = pulsevs::studies::DrawRandomPoses(o, view, D);
  ASSERT_EQ(poses.size(), 200u);
  const Pose first = FirstKept(o, view, D);
  EXPECT_LT((poses[0].rotation() - first.rotation()).norm(), 1e-15);
  EXPECT_LT((poses[0].translation() - first.translation()).norm(), 1e-15);
  const Eigen::Vector3d c(0, 0, D);
  double largest_rotation = 0.0;
  for (const Pose& X : poses) {
    const Eigen::Vector3d delta = X.translation() - (c - X.rotation() * c);
    EXPECT_LE(std::abs(delta.x()), 0.2);
    EXPECT_LE(std::abs(delta.y()), 0.2);
    EXPECT_LE(std::abs(delta.z()), 0.25);
    EXPECT_LE(StartView::TiltDeg(X), 60.0 + 1e-9);
    EXPECT_GE(view.BorderPx(X), 20.0);
    for (const Eigen::Vector3d& P : view.points_Cs) EXPECT_GT((X.inverse() * P).z(), 0.0);
    largest_rotation = std::max(largest_rotation, X.ThetaU().norm());
  }
  EXPECT_GT(largest_rotation, 150.0 * M_PI / 180.0);  // the draw spans the half-turns
}

TEST(RandomPoses, RangesThatLeaveTheTargetOutOfViewRunOutOfDraws) {
  RandomPoseOptions o;
  o.count = 3;
  o.max_translation_m = 10.0;
  o.max_depth_m = 0.0;
  o.in_view_px = 300.0;  // more than half the image's height: never
  const std::string e = test::ErrorOf(
      [&] { pulsevs::studies::DrawRandomPoses(o, View(), 0.5, "study.yaml: random"); });
  EXPECT_NE(e.find("study.yaml: random: only 0 of 3 poses in view"), std::string::npos) << e;
  EXPECT_NE(e.find("after 3000 draws"), std::string::npos) << e;
}

TEST(PaperCases, InViewKeepsTheNineThatStartInViewWithTheDefaultCamera) {
  const std::vector<pulsevs::control::PaperCase> cases =
      pulsevs::studies::InViewPaperCases(View(), 0.5);
  ASSERT_EQ(cases.size(), 9u);
  for (const auto& c : cases) {
    EXPECT_FALSE(c.phi_xf_deg == 60 && c.phi_yf_deg == 60) << c.phi_z_deg;
  }
  // (60, 60, .) start inside the image, but 85 deg off the optical axis.
  const Pose X = pulsevs::control::PaperInitialPose({60, 60, 30}, 0.5);
  EXPECT_GT(View().BorderPx(X), 0.0);
  EXPECT_GT(StartView::TiltDeg(X), pulsevs::studies::kMaxObservableTiltDeg);
}

int Cli(const std::string& args, std::string* out, std::string* err = nullptr) {
  std::string line = PULSEVS_BINARY;
  line += " visibility ";
  line += args;
  return test::Shell(line, TempDir(), out, err);
}

std::string Study(const std::string& name, const std::string& body) {
  std::string text = "base: ";
  text += ScenarioPath();
  text += '\n';
  text += body;
  return test::WriteFile(TempDir(), name, text);
}

const char kTinyStudy[] =
    "strategies: [none]\n"
    "modes: [gain, pwm, pfm]\n"
    "paper_cases: none\n"
    "random: {count: 2, seed: 3}\n"
    "max_time_s: 10\n";

TEST(VisibilityCommand, ATinyStudyGivesTheSameBytesWithOneAndTwoJobs) {
  const std::string study = Study("tiny.yaml", kTinyStudy);
  std::string out;
  const fs::path d1 = TempDir() / "jobs1", d2 = TempDir() / "jobs2";
  ASSERT_EQ(Cli(study + " --out " + d1.string() + " --jobs 1", &out), 0) << out;
  ASSERT_EQ(Cli(study + " --out " + d2.string() + " --jobs 2", &out), 0) << out;
  for (const char* f : {"runs.csv", "visibility.csv", "visibility.md"}) {
    const std::string a = test::ReadFile((d1 / f).string());
    EXPECT_FALSE(a.empty()) << f;
    EXPECT_EQ(a, test::ReadFile((d2 / f).string())) << f;
  }
  const std::string runs = test::ReadFile((d1 / "runs.csv").string());
  EXPECT_EQ(runs.substr(0, runs.find('\n')),
            "pose_id,source,phi_xf_deg,phi_yf_deg,phi_z_deg,tx,ty,tz,rx,ry,rz,strategy,mode,"
            "status,frames,frames_invalid,success,min_border_px,active_fraction,"
            "convergence_time_s,t_ideal_s,convergence_ratio,convergence_time_translation_s,"
            "convergence_time_rotation_s,path_length_m,path_ratio,rotation_path_rad,"
            "rotation_excursion_rad,epsilon_table,delta_table");
  int lines = 0;
  for (char c : runs) lines += c == '\n' ? 1 : 0;
  EXPECT_EQ(lines, 1 + 2 * 3);  // 2 poses x 1 strategy x 3 modes
  EXPECT_NE(runs.find("\n0,random,,,,"), std::string::npos) << runs;
  // Strategy none on the ideal pose is the ideal run with a camera bound, which measures
  // and changes nothing: each mode converges at its ideal time (ratio 1), in view.
  std::istringstream in(runs);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    const std::vector<std::string> f = pulsevs::io::SplitList(line);
    ASSERT_EQ(f.size(), 30u) << line;
    EXPECT_EQ(f[13], "converged") << line;
    EXPECT_EQ(f[21], "1") << line;        // convergence_ratio
    EXPECT_FALSE(f[17].empty()) << line;  // min_border_px: measured
  }
  const std::string md = test::ReadFile((d1 / "visibility.md").string());
  EXPECT_NE(md.find("| random | none | pfm | 2 |"), std::string::npos) << md;
  int entries = 0;
  for (const auto& e : fs::directory_iterator(d1))
    entries += e.path().filename() != ".pulsevs-manifest";
  EXPECT_EQ(entries, 3);  // no part files left
}

TEST(VisibilityCommand, BadStudiesAreOneLineInputErrorsAndWriteNothing) {
  const struct {
    const char* body;
    const char* expect;
  } cases[] = {
      {"strategies: [none]\nstrategy: [none]\n", "strategy: unknown key"},
      {"modes: [gain]\n", "strategies: missing required key"},
      {"strategies: [none, sideways]\n", "strategies: expected none, switched, hybrid or barrier"},
      {"strategies: [none, none]\n", "duplicate strategy 'none'"},
      {"strategies: [none]\nrandom: {count: 0}\n", "random.count: expected 1 to 10000"},
      {"strategies: [none]\nrandom: {max_tilt_deg: 90}\n", "random.max_tilt_deg"},
      {"strategies: [none]\nrandom: {seed: 1.5}\n", "random.seed"},
      {"strategies: [none]\nrandom: {colour: red}\n", "random.colour"},
      {"strategies: [none]\npaper_cases: some\n", "paper_cases: expected in-view, none"},
      {"strategies: [none]\npaper_cases: [[10, 10]]\n", "paper_cases: element 0: expected [phi_xf"},
      {"strategies: [none]\npaper_cases: [[10, 10, 400]]\n", "paper_cases: element 0: "},
      {"strategies: [none]\npaper_cases: [[10, 10, 30], [10, 10, 30]]\n", "duplicate case"},
      {"strategies: [none]\npaper_cases: none\n", "no initial pose"},
      {"strategies: [none]\nmax_time_s: 0\n", "max_time_s: expected a duration"},
      {"strategies: [none]\nmodes: [gain, gain]\n", "modes"},
  };
  int k = 0;
  for (const auto& c : cases) {
    const std::string study = Study("bad" + std::to_string(k) + ".yaml", c.body);
    const fs::path dir = TempDir() / ("bad-out" + std::to_string(k++));
    std::string out, err;
    EXPECT_EQ(Cli(study + " --out " + dir.string(), &out, &err), 2) << c.body << err;
    EXPECT_NE(err.find(study), std::string::npos) << err;
    EXPECT_NE(err.find(c.expect), std::string::npos) << c.body << err;
    EXPECT_EQ(err.find('\n'), err.size() - 1) << err;  // one line
    EXPECT_FALSE(fs::exists(dir)) << c.body;
  }
}

}  // namespace
