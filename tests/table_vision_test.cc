// `pulsevs table --vision`: the paper's cases through rendered images with the wide camera,
// noise-free, against the ideal table; unobservable cases flagged, never dropped; on the
// default camera, the cases chosen with and without a visibility strategy.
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

// The rows of a table.csv: the header's names, then one field list per row.
struct Csv {
  std::vector<std::string> head;
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> lines;
  std::size_t Col(const std::string& k) const {
    return static_cast<std::size_t>(std::find(head.begin(), head.end(), k) - head.begin());
  }
};
Csv ReadCsv(const std::string& path) {
  std::stringstream in(test::ReadFile(path));
  std::string line;
  Csv c;
  std::getline(in, line);
  c.head = io::SplitList(line);
  while (std::getline(in, line)) {
    c.rows.push_back(io::SplitList(line));
    c.lines.push_back(line);
  }
  return c;
}

// Runs `table --vision --seeds 1 --jobs 2` into dir/<name>_out on a scenario of the default
// 640x480 camera (or `camera`), noise-free, with runs of max_time_s (the cases are chosen at
// the start with a strategy, from the ideal trajectory over the run without: not from the
// images); returns the folder and its table.csv.
struct TableRun {
  std::string out;
  Csv csv;
};
TableRun RunTable(const fs::path& dir, const std::string& name, const std::string& visibility,
                  const std::string& max_time_s, const std::string& camera = "default-640x480") {
  std::string y = "target: {side_m: 0.1}\ncontrol: {visibility: ";
  y += visibility;
  y += ", visibility_margin_px: 30}\nrun: {max_time_s: ";
  y += max_time_s;
  y += "}\nmodes: [gain, pwm, pfm]\n";
  y += "vision: {target: paper-dots, camera: ";
  y += camera;
  y += ", noise_sigma: 0, blur_sigma_px: 0, msaa: 1}\n";
  const std::string scenario = test::WriteFile(dir, name + ".yaml", y);
  TableRun r{(dir / (name + "_out")).string(), {}};
  std::string log;
  const std::string cmd = std::string(PULSEVS_BINARY) + " table --vision --scenario " + scenario +
                          " --seeds 1 --jobs 2 --out " + r.out;
  EXPECT_EQ(test::Shell(cmd, dir, &log), 0) << log;
  r.csv = ReadCsv(r.out + "/table.csv");
  return r;
}

// With a strategy every case whose features start in the default camera's image is run (9 of
// 12: every case starts in view, the (60, 60, ·) cases 85° off the optical axis stay flagged
// as they were); the strategy is named above the markdown table and in a CSV column.
TEST(TableVision, WithAStrategyEveryCaseThatStartsInViewIsRun) {
  const fs::path dir = test::TempDir("table_vision_test");
  const auto [out, csv] = RunTable(dir, "barrier", "barrier", "0.08");
  ASSERT_GE(csv.head.size(), 3u);
  EXPECT_EQ(
      std::vector<std::string>(csv.head.end() - 4, csv.head.end()),
      (std::vector<std::string>{"note", "visibility", "converged", "convergence_time_s_mean"}));
  int run = 0, flagged = 0;
  for (std::size_t i = 0; i < csv.rows.size(); ++i) {
    const std::vector<std::string>& f = csv.rows[i];
    SCOPED_TRACE(csv.lines[i]);
    ASSERT_EQ(f.size(), csv.head.size());
    EXPECT_EQ(f[csv.Col("visibility")], "barrier");
    if (f[0] == "60" && f[1] == "60") {
      ++flagged;
      EXPECT_EQ(f[csv.Col("seeds")], "0");
      EXPECT_EQ(f[csv.Col("note")],
                "\"not observable: the plate starts 85 deg off the optical axis\"");
      continue;
    }
    ++run;
    EXPECT_EQ(f[csv.Col("seeds")], "1");
    EXPECT_EQ(f[csv.Col("note")], "");
  }
  EXPECT_EQ(run, 18);  // 9 cases x {pwm, pfm}
  EXPECT_EQ(flagged, 6);
  const std::string md = test::ReadFile(out + "/table.md");
  EXPECT_EQ(md.rfind("Visibility constraint: barrier (control.visibility), margin 30 px", 0), 0u)
      << md;
  EXPECT_NE(md.find("| note | converged | t conv (s) |\n"), std::string::npos) << md;
  const std::string study = test::ReadFile(out + "/study.yaml");
  EXPECT_NE(study.find("cases: [[10,10,30], [10,10,100], [10,10,180], [60,10,30], [60,10,100], "
                       "[60,10,180], [10,60,30], [10,60,100], [10,60,180]]"),
            std::string::npos)
      << study;
}

// With control.visibility none the selection is today's: on the default camera only the cases
// whose ideal trajectory keeps the features in the image run (5 of 12: the others leave it by
// 0.44 s, inside the run), and the table has neither the strategy line nor the strategy's
// columns.
TEST(TableVision, WithoutAStrategyOnlyTheCasesThatStayInViewAreRun) {
  const fs::path dir = test::TempDir("table_vision_test");
  const auto [out, csv] = RunTable(dir, "none", "none", "0.5");
  ASSERT_FALSE(csv.head.empty());
  EXPECT_EQ(csv.head.back(), "note");
  int run = 0, leave = 0, tilted = 0;
  for (const std::string& line : csv.lines) {
    SCOPED_TRACE(line);
    if (line.find("its features leave this camera's image at t = ") != std::string::npos) {
      ++leave;
    } else if (line.find("not observable: the plate starts 85 deg off") != std::string::npos) {
      ++tilted;
    } else {
      ++run;
      EXPECT_NE(line.find(",1,"), std::string::npos);
    }
  }
  EXPECT_EQ(run, 10);
  EXPECT_EQ(leave, 8);
  EXPECT_EQ(tilted, 6);
  EXPECT_EQ(test::ReadFile(out + "/table.md").rfind("| case | mode |", 0), 0u);
}

// A case that starts out of view says how many features are out, and the farthest by how
// much: a 640x480 camera with fx = 2400 px (15°) sees all four features of (60, 10, 30),
// (60, 10, 180) and (10, 60, 100) at the start and not those of the others.
TEST(TableVision, WithAStrategyACaseThatStartsOutOfViewSaysWhichFeatureAndHowFar) {
  const fs::path dir = test::TempDir("table_vision_test");
  const std::string camera =
      test::WriteFile(dir, "narrow-640x480.yaml",
                      "image_width: 640\nimage_height: 480\ncamera_matrix: {rows: 3, cols: 3, "
                      "data: [2400, 0, 319.5, 0, 2400, 239.5, 0, 0, 1]}\n");
  const Csv csv = RunTable(dir, "narrow", "switched", "0.08", camera).csv;
  std::map<std::string, std::string> note;  // by case, of the pwm rows
  for (const std::vector<std::string>& f : csv.rows) {
    ASSERT_EQ(f.size(), csv.head.size());  // no comma in a note
    EXPECT_EQ(f[csv.Col("visibility")], "switched");
    if (f[3] == "pwm") note[f[0] + "," + f[1] + "," + f[2]] = f[csv.Col("note")];
  }
  ASSERT_EQ(note.size(), 12u);
  for (const char* seen : {"60,10,30", "60,10,180", "10,60,100"}) EXPECT_EQ(note[seen], "");
  EXPECT_EQ(note["10,10,30"],
            "\"not observable: it starts out of view: 4 of 4 features outside the image (feature "
            "3 is 90 px outside it at u = 231 v = 569 px)\"");
  EXPECT_EQ(note["60,10,100"].rfind("\"not observable: it starts out of view: 2 of 4 features "
                                    "outside the image (feature 2 is 59 px outside it at u = ",
                                    0),
            0u)
      << note["60,10,100"];
  EXPECT_NE(note["60,60,100"].find("; the plate starts 85 deg off the optical axis\""),
            std::string::npos)
      << note["60,60,100"];
  int flagged = 0;
  for (const auto& [c, why] : note) flagged += why.rfind("\"not observable: ", 0) == 0;
  EXPECT_EQ(flagged, 9);
}

// A --resume that is refused writes nothing: DIR/study.yaml of other runs stays as it was
// (it used to be rewritten before the sweep refused the folder), and DIR/runs linked out of
// DIR is refused before anything is written through it.
TEST(TableVision, ARefusedFolderIsLeftAsItWas) {
  const fs::path dir = test::TempDir("table_vision_test");
  const std::string scenario =
      test::WriteFile(dir, "refused.yaml", "vision: {target: paper-dots, camera: wide-1280x960}\n");
  const fs::path out = dir / "refused_out";
  fs::create_directories(out / "runs");
  test::WriteFile(out / "runs", "sweep.json", "{}\n");
  const std::string old_study = "# Written by pulsevs table --vision.\nbase: elsewhere.yaml\n";
  test::WriteFile(out, "study.yaml", old_study);
  const std::string cmd =
      std::string(PULSEVS_BINARY) + " table --vision --scenario " + scenario + " --seeds 2 --out ";
  std::string log;
  EXPECT_EQ(test::Shell(cmd + out.string(), dir, &log), 2) << log;
  EXPECT_NE(log.find(out.string() + "/study.yaml: holds another study"), std::string::npos) << log;
  EXPECT_EQ(test::ReadFile((out / "study.yaml").string()), old_study);
  EXPECT_FALSE(fs::exists(out / "table.csv"));
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(out)) names.push_back(e.path().filename());
  EXPECT_EQ(names.size(), 2u);  // study.yaml, runs: no staging folder, no manifest

  const fs::path linked = dir / "linked_out", elsewhere = dir / "linked_elsewhere";
  fs::create_directories(linked);
  fs::create_directories(elsewhere);
  fs::create_directory_symlink(elsewhere, linked / "runs");
  EXPECT_EQ(test::Shell(cmd + linked.string(), dir, &log), 2) << log;
  EXPECT_NE(log.find(linked.string() + "/runs: is a symbolic link"), std::string::npos) << log;
  EXPECT_TRUE(fs::is_empty(elsewhere));
  EXPECT_FALSE(fs::exists(linked / "study.yaml"));
}

}  // namespace
}  // namespace pulsevs
