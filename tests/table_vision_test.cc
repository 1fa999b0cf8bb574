// `pulsevs table --vision`: the paper's cases through rendered images with the wide camera,
// noise-free, against the ideal table; unobservable cases flagged, never dropped.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "io/text.h"
#include "tests/test_util.h"

namespace pulsevs {
namespace {

namespace fs = std::filesystem;

TEST(TableVision, NoiseFreeImagesReproduceTheIdealTableAndFlagWhatCannotBeSeen) {
  const fs::path dir = test::TempDir("table_vision_test");
  const std::string scenario = test::WriteFile(dir, "clean.yaml",
                                               "target: {side_m: 0.1}\n"
                                               "modes: [gain, pwm, pfm]\n"
                                               "vision: {target: paper-dots, camera: "
                                               "wide-1280x960, noise_sigma: 0, blur_sigma_px: 0, "
                                               "msaa: 4}\n");
  const std::string out = (dir / "out").string();
  std::string log;
  const std::string cmd = std::string(PULSEVS_BINARY) + " table --vision --scenario " + scenario +
                          " --seeds 1 --jobs 2 --format csv --out " + out;
  ASSERT_EQ(test::Shell(cmd, dir, &log), 0) << log;
  const std::string csv = test::ReadFile(out + "/table.csv");
  std::stringstream in(csv);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("phi_xf_deg,phi_yf_deg,phi_z_deg,mode,seeds,epsilon_ideal,delta_ideal,"
                       "epsilon_table_mean,epsilon_table_min,epsilon_table_max,",
                       0),
            0u)
      << line;
  const std::vector<std::string> head = io::SplitList(line);
  auto col = [&head](const std::string& k) {
    return static_cast<std::size_t>(std::find(head.begin(), head.end(), k) - head.begin());
  };
  int rows = 0, flagged = 0, compared = 0;
  while (std::getline(in, line)) {
    ++rows;
    const std::vector<std::string> f = io::SplitList(line);
    SCOPED_TRACE(line);
    const bool unobservable = line.find("not observable") != std::string::npos;
    if (f[0] == "60" && f[1] == "60") {  // the plate starts 85° off the optical axis
      EXPECT_NE(line.find("the plate starts 85 deg off the optical axis"), std::string::npos);
    }
    if (f[0] == "60" && f[1] == "10" && f[2] == "180") {  // swings out of even a 90° view
      EXPECT_NE(line.find("its features leave this camera's image at t = "), std::string::npos);
    }
    if (unobservable) {
      EXPECT_EQ(f[col("seeds")], "0");  // listed, not run
      ++flagged;
      continue;
    }
    EXPECT_EQ(f[col("seeds")], "1");
    if (f[col("frames_invalid")] != "0") continue;  // a case that loses frames takes its own path
    // The bound, 5 %, on ε and Δ (with 4x MSAA: without it the rendering's own
    // centre bias takes PFM on (10, 10, 30) to −5.6 %); PWM, far above that bias, 1 %.
    for (const char* k : {"epsilon", "delta"}) {
      const double ideal = std::stod(f[col(std::string(k) + "_ideal")]);
      const double images = std::stod(f[col(std::string(k) + "_table_mean")]);
      EXPECT_NEAR(images / ideal, 1.0, f[3] == "pwm" ? 0.01 : 0.05) << k;
    }
    ++compared;
  }
  EXPECT_EQ(rows, 24);  // 12 cases x {pwm, pfm}
  EXPECT_EQ(flagged, 8);
  EXPECT_EQ(compared, 16);  // every observable case loses no frame
  EXPECT_TRUE(fs::is_regular_file(out + "/table.md"));
  EXPECT_TRUE(fs::is_regular_file(out + "/runs/results.csv"));
}

}  // namespace
}  // namespace pulsevs
