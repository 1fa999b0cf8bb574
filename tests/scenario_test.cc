// Scenario files and the `pulsevs table` / `pulsevs run` command line.
#include "sim/scenario.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include "control/experiment.h"
#include "core/error.h"
#include "tests/test_util.h"

namespace pulsevs::sim {
namespace {

namespace fs = std::filesystem;

fs::path TempDir() { return test::TempDir("scenario_test"); }

std::string Write(const std::string& name, const std::string& text) {
  return test::WriteFile(TempDir(), name, text);
}

using test::ErrorOf;

int Cli(const std::string& args, std::string* output = nullptr) {
  std::string line = PULSEVS_BINARY;
  line += ' ';
  line += args;
  return test::Shell(line, TempDir(), output);
}

TEST(Scenario, PaperFileEqualsBuiltInDefaults) {
  const ScenarioFile f =
      LoadScenario(std::string(PULSEVS_SOURCE_DIR) + "/assets/scenarios/paper.yaml");
  const ScenarioFile d = PaperScenario();
  EXPECT_EQ(f.options.time.ts, d.options.time.ts);
  EXPECT_EQ(f.options.time.tbar, d.options.time.tbar);
  EXPECT_EQ(f.options.lambda, d.options.lambda);
  EXPECT_EQ(f.options.e_final, d.options.e_final);
  EXPECT_EQ(f.options.depth_m, d.options.depth_m);
  EXPECT_EQ(f.options.target_side_m, d.options.target_side_m);
  EXPECT_EQ(f.options.refresh, d.options.refresh);
  EXPECT_EQ(f.options.quantization, d.options.quantization);
  EXPECT_EQ(f.options.max_time_s, d.options.max_time_s);
  EXPECT_EQ(f.options.modes, d.options.modes);
}

struct BadCase {
  const char* yaml;
  const char* key;    // must appear in the message
  const char* value;  // must appear in the message
};

TEST(Scenario, MalformedFilesNameFileKeyAndValue) {
  const BadCase cases[] = {
      {"time: {ts: 0, tbar: 0.04}\n", "time.ts", "0"},
      {"time: {ts: -0.002, tbar: 0.04}\n", "time.ts", "-0.002"},
      {"time: {ts: 0.003, tbar: 0.04}\n", "time.tbar", "13.33"},
      {"control: {duty_v: 1.5}\n", "control.duty_v", "1.5"},
      {"control: {duty_v: 0.33}\n", "control.duty_v", "0.33"},
      {"control: {lambda: .nan}\n", "control.lambda", ".nan"},
      {"control: {lambda: abc}\n", "control.lambda", "abc"},
      {"control: {pose_refresh: sometimes}\n", "control.pose_refresh", "sometimes"},
      {"control: {visibility: wall}\n", "control.visibility", "wall"},
      {"control: {visibility_margin_px: -3}\n", "control.visibility_margin_px", "-3"},
      {"control: {visibility_zone_px: 0}\n", "control.visibility_zone_px", "0"},
      {"control: {visibility_rate: .inf}\n", "control.visibility_rate", ".inf"},
      {"control: {visibility_camera: no-such-camera}\n", "control.visibility_camera",
       "no-such-camera"},
      {"control: {visibility: barrier, visibility_margin_px: 300}\n",
       "control.visibility_margin_px", "leaves no window in the 640 x 480 image"},
      {"control: {visibility: barrier, visibility_rate: 100}\n", "control.visibility_rate",
       "at most 1/tbar"},
      {"contrl: {lambda: 1}\n", "contrl", "unknown key"},
      {"control: {lamda: 1}\n", "control.lamda", "unknown key"},
      {"modes: [gain, pwn]\n", "modes", "pwn"},
      {"modes: [gain, pwm, gain]\n", "modes", "duplicate mode 'gain'"},
      {"modes: [gain, '']\n", "modes", "empty item"},
      {"modes: []\n", "modes", "at least one mode"},
      {"initial: {paper_case: [10, .nan, 180]}\n", "initial.paper_case", ".nan"},
      {"initial: {pose: [0, 0, 0, 0, 0, .inf]}\n", "initial.pose", ".inf"},
      {"desired_depth_m: -1\n", "desired_depth_m", "-1"},
      // Finite but meaningless (θ² overflows, sin loses every digit): bounded at the input.
      {"initial: {paper_case: [1e300, 0, 0]}\n", "initial.paper_case", "[-360, 360] deg"},
      {"initial: {paper_case: [10, 10, 360.5]}\n", "initial.paper_case", "360.5"},
      {"initial: {pose: [0, 0, 0, 1e300, 0, 0]}\n", "initial.pose", "|θu| <= 2π rad"},
      {"initial: {pose: [2e3, 0, 0, 0, 0, 0]}\n", "initial.pose", "[2000, 0, 0] m"},
      {"initial: {paper_case: [10, 60]}\n", "initial.paper_case", "3 angles"},
      {"run: {max_time_s: .inf}\n", "run.max_time_s", ".inf"},
      {"vision: {occlude: {feature: -1}}\n", "vision.occlude.feature", "-1"},
      {"vision: {occlude: {feature: 1, form_s: 2}}\n", "vision.occlude.form_s", "unknown key"},
      {"vision: {noise_sigma: -2}\n", "vision.noise_sigma", "-2"},
      {"vision: {drop_probability: 1.0}\n", "vision.drop_probability", "1"},
      {"vision: {egl_platform: x11}\n", "vision.egl_platform", "x11"},
      // The renderer's own bounds (brightness > 0), at load time.
      {"vision: {brightness: 0}\n", "vision.brightness", "got 0"},
      {"vision: {brightness: 150}\n", "vision.brightness", "150"},
      // The renamed brightness gain: the old key names the new ones.
      {"vision: {exposure: 2}\n", "vision.exposure", "renamed 'brightness'"},
      {"vision: {exposure_time_s: -0.01}\n", "vision.exposure_time_s", "-0.01"},
      {"vision: {shutter: leaf}\n", "vision.shutter", "global or rolling"},
      {"vision: {readout_s: 2}\n", "vision.readout_s", "2"},
      {"vision: {exposure_offset_s: -1}\n", "vision.exposure_offset_s", "-1"},
      {"vision: {blur_sigma_px: 25}\n", "vision.blur_sigma_px", "25"},
      {"vision: {msaa: 3}\n", "vision.msaa", "3"},
      {"vision: {occlude: {feature: 1, from_s: -1}}\n", "vision.occlude.from_s", "-1"},
      {"vision: {filter: kalman}\n", "vision.filter", "kalman"},
      {"vision: {filter: ekf, ekf: {process_noise_v: -1}}\n", "vision.ekf.process_noise_v", "-1"},
      {"vision: {filter: ekf, ekf: {motion: imu}}\n", "vision.ekf.motion", "imu"},
      {"control: {pose_refresh: poly1}\nvision: {filter: ekf}\n", "vision.filter", "poly1"},
  };
  int i = 0;
  for (const BadCase& c : cases) {
    const std::string path = Write("bad" + std::to_string(i++) + ".yaml", c.yaml);
    const std::string e = ErrorOf([&] { LoadScenario(path); });
    EXPECT_NE(e.find(path), std::string::npos) << c.yaml << " -> " << e;
    EXPECT_NE(e.find(c.key), std::string::npos) << c.yaml << " -> " << e;
    EXPECT_NE(e.find(c.value), std::string::npos) << c.yaml << " -> " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << "one line: " << e;
  }
  EXPECT_NE(ErrorOf([] { LoadScenario("/nonexistent/s.yaml"); }).find("cannot read"),
            std::string::npos);
  const std::string broken = Write("broken.yaml", "control: {lambda: [1, 2\n");
  EXPECT_NE(ErrorOf([&] { LoadScenario(broken); }).find("malformed YAML"), std::string::npos);
}

TEST(Scenario, ValidateVisionNamesTheKeyWithTheRendererBounds) {
  std::string key;
  EXPECT_EQ(ValidateVision(VisionSection{}, &key), "");
  VisionSection v;
  v.loop.formation.brightness = 0.0;
  EXPECT_NE(ValidateVision(v, &key).find("got 0"), std::string::npos);
  EXPECT_EQ(key, "brightness");
  v = VisionSection{};
  v.loop.drop_probability = 1.0;
  EXPECT_NE(ValidateVision(v, &key), "");
  EXPECT_EQ(key, "drop_probability");
}

TEST(Scenario, InitialPoseOfACaseAPoseOrTheDefaultCase) {
  ScenarioFile s = PaperScenario();
  const Pose fallback = InitialPose(s);  // neither given: the paper case (10, 10, 180)
  const Pose expected = control::PaperInitialPose({10, 10, 180}, s.options.depth_m);
  EXPECT_TRUE(fallback.translation().isApprox(expected.translation()));
  EXPECT_TRUE(fallback.rotation().isApprox(expected.rotation()));
  s.paper_case = control::PaperCase{10, 60, 100};
  const Pose c = InitialPose(s);
  EXPECT_TRUE(c.rotation().isApprox(control::PaperInitialPose({10, 60, 100}, 0.5).rotation()));
  s.paper_case.reset();
  s.initial_pose = Pose::FromTranslationThetaU({0.01, 0, 0}, {0, 0, 0.1});
  EXPECT_EQ(InitialPose(s).translation().x(), 0.01);
}

TEST(Scenario, NumberListsAreFiniteWithNoStrayComma) {
  EXPECT_EQ(ParseNumberList("10, 60,100", 3, "--case"), (std::vector<double>{10, 60, 100}));
  for (const char* bad : {"10,nan,30", "10,inf,30", "10,10,30,", "10,,30", "10,10", "1,2,3,4"}) {
    const std::string e = ErrorOf([&] { ParseNumberList(bad, 3, "--case"); });
    EXPECT_NE(e.find("--case"), std::string::npos) << bad << " -> " << e;
    EXPECT_NE(e.find(bad), std::string::npos) << bad << " -> " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << "one line: " << e;
  }
}

TEST(Cli, BadScenarioExitsTwoAndWritesNothing) {
  const std::string bad = Write("cli_bad.yaml", "time: {ts: 0.003, tbar: 0.04}\n");
  const fs::path out = TempDir() / "should_not_exist";
  fs::remove_all(out);
  std::string msg;
  EXPECT_EQ(Cli("run " + bad + " --case 10,10,30 --out " + out.string(), &msg), 2);
  EXPECT_NE(msg.find("time.tbar"), std::string::npos) << msg;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(Cli("run --case 10,abc,30 --out " + out.string(), &msg), 2);
  EXPECT_NE(msg.find("abc"), std::string::npos) << msg;
  EXPECT_EQ(Cli("run --case 10,10,30 --modes gain,xyz --out " + out.string(), &msg), 2);
  EXPECT_EQ(Cli("run --case 10,10,30 --modes gain,pwm, --out " + out.string(), &msg), 2);
  EXPECT_NE(msg.find("empty item"), std::string::npos) << msg;
  EXPECT_EQ(Cli("run --case 10,10,30 --modes gain,gain --out " + out.string(), &msg), 2);
  EXPECT_NE(msg.find("duplicate mode 'gain'"), std::string::npos) << msg;
  EXPECT_EQ(Cli("run --case 10,nan,30 --out " + out.string(), &msg), 2);
  EXPECT_NE(msg.find("'nan'"), std::string::npos) << msg;
  EXPECT_EQ(Cli("run --case 10,10,30, --out " + out.string(), &msg), 2);
  EXPECT_NE(msg.find("empty item"), std::string::npos) << msg;
  const std::string exposure0 = Write("cli_exposure0.yaml", "vision: {brightness: 0}\n");
  EXPECT_EQ(Cli("run " + exposure0 + " --case 10,10,30 --out " + out.string(), &msg), 2);
  EXPECT_NE(msg.find("vision.brightness"), std::string::npos) << msg;
  const std::string renamed = Write("cli_renamed.yaml", "vision: {exposure: 2}\n");
  EXPECT_EQ(Cli("run " + renamed + " --case 10,10,30 --out " + out.string(), &msg), 2);
  EXPECT_NE(msg.find("renamed 'brightness'"), std::string::npos) << msg;
  // A bad --out is found before the simulation, named with what is there.
  EXPECT_EQ(Cli("run --case 10,10,30 --out /dev/null/x", &msg), 2);
  EXPECT_NE(msg.find("run: --out /dev/null/x: cannot be created"), std::string::npos) << msg;
  EXPECT_EQ(Cli("run --case 10,10,30 --dump-images -2 --out " + out.string(), &msg), 2);
  EXPECT_NE(msg.find("--dump-images: expected a frame count >= 0"), std::string::npos) << msg;
  EXPECT_EQ(Cli("table --format xml", &msg), 2);
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, HelpOnEveryCommand) {
  for (const char* cmd : {"", "table", "run"}) {
    std::string msg;
    EXPECT_EQ(Cli(std::string(cmd) + " --help", &msg), 0) << cmd;
    EXPECT_NE(msg.find("Usage"), std::string::npos) << cmd;
  }
}

TEST(Cli, RunWritesTracesAndSummary) {
  const fs::path out = TempDir() / "run_ok";
  fs::remove_all(out);
  ASSERT_EQ(Cli("run --case 10,10,30 --modes gain,pwm,pfm --no-timing --out " + out.string()), 0);
  for (const char* f : {"summary.json", "trace_gain.csv", "trace_pwm.csv", "trace_pfm.csv"}) {
    EXPECT_TRUE(fs::exists(out / f)) << f;
  }
  std::ifstream in(out / "trace_pwm.csv");
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header,
            "t,tx,ty,tz,rx,ry,rz,vx,vy,vz,wx,wy,wz,gain_v,gain_w,px,py,x0,y0,x1,y1,x2,y2,x3,y3");
  int rows = 0;
  for (std::string line; std::getline(in, line);) ++rows;
  EXPECT_EQ(rows, 3177 + 1);  // N ticks + the final pose
  // Byte-identical when run again.
  const fs::path out2 = TempDir() / "run_ok2";
  ASSERT_EQ(Cli("run --case 10,10,30 --modes gain,pwm,pfm --no-timing --out " + out2.string()), 0);
  for (const char* f : {"summary.json", "trace_pfm.csv"}) {
    std::ifstream a(out / f), b(out2 / f);
    std::stringstream sa, sb;
    sa << a.rdbuf();
    sb << b.rdbuf();
    EXPECT_EQ(sa.str(), sb.str()) << f;
  }
}

}  // namespace
}  // namespace pulsevs::sim
