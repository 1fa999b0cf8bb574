// Settings defined once (core/settings.h): the loader, the checks, the echo and the key list
// all read the same definitions; the enum name tables (core/enum_names.h).
#include "core/settings.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "control/experiment.h"
#include "core/enum_names.h"
#include "io/text.h"
#include "sim/scenario.h"
#include "sim/settings_json.h"
#include "studies/keys.h"
#include "studies/sweep_study.h"
#include "test_util.h"

namespace pulsevs {
namespace {

namespace fs = std::filesystem;
using sim::LoadScenario;
using studies::KeyInfo;
using test::ErrorOf;

std::string Write(const std::string& name, const std::string& text) {
  const fs::path p = test::TempDir("settings_test") / name;
  std::ofstream(p) << text;
  return p.string();
}

TEST(Bounds, OpenAndClosedEndsAndTheirText) {
  settings::Bounds b;
  EXPECT_TRUE(b.Contains(-1e300));
  EXPECT_FALSE(b.Contains(std::nan("")));
  EXPECT_EQ(b.Text(), "");
  b.lo = 0;
  b.lo_open = true;
  EXPECT_FALSE(b.Contains(0.0));
  EXPECT_TRUE(b.Contains(1e-300));
  EXPECT_EQ(b.Text(), "> 0");
  b.hi = 1;
  EXPECT_TRUE(b.Contains(1.0));
  EXPECT_EQ(b.Text(), "(0, 1]");
  b.hi_open = true;
  EXPECT_FALSE(b.Contains(1.0));
  EXPECT_EQ(b.Text(), "(0, 1)");
}

// Every bounded number of the scenario, at its ends: a value just inside loads, a value just
// outside is refused with the file, the dotted key and the range. The loader is driven by the
// same definitions as the key list.
TEST(ScenarioSettings, EveryBoundedNumberIsCheckedAtItsEndsByTheLoader) {
  const std::string base = Write("base.yaml", "name: t\nvision: {}\nrobot: {}\n");
  int checked = 0;
  for (const KeyInfo& k : studies::ScenarioKeys()) {
    if (k.type != "number" || k.range.empty() || k.range.find('[') == std::string::npos) {
      continue;
    }
    // "[lo, hi]": the closed lower end.
    const std::string lo = k.range.substr(1, k.range.find(',') - 1);
    SCOPED_TRACE(k.key + " " + k.range);
    if (k.key.starts_with("initial.")) continue;
    const double x = std::stod(lo);
    EXPECT_EQ(ErrorOf([&] { LoadScenario(base, {{k.key, lo}}); }), "");
    const std::string below = io::Num(x - 1.0);
    const std::string e = ErrorOf([&] { LoadScenario(base, {{k.key, below}}); });
    EXPECT_NE(e.find(base + ": " + k.key + ": expected"), std::string::npos) << e;
    EXPECT_NE(e.find("got " + below), std::string::npos) << e;
    ++checked;
  }
  EXPECT_GE(checked, 8);
}

TEST(ScenarioSettings, MessagesNameFileKeyValueAndChoices) {
  const std::string f = Write("bad.yaml", "vision: {noise_sigma: 300}\n");
  EXPECT_EQ(ErrorOf([&] { LoadScenario(f); }),
            f + ": vision.noise_sigma: expected a number in [0, 255] (gray levels), got 300");
  const std::string g = Write("enum.yaml", "control: {quantization: up}\n");
  EXPECT_EQ(ErrorOf([&] { LoadScenario(g); }),
            g + ": control.quantization: expected nearest, floor or ceil, got 'up'");
  const std::string h = Write("occ.yaml", "vision: {occlude: {from_s: 1}}\n");
  EXPECT_EQ(ErrorOf([&] { LoadScenario(h); }),
            h + ": vision.occlude.feature: missing required key");
  const std::string u = Write("unknown.yaml", "robot: {drive: {mode: pi, gain: 3}}\n");
  EXPECT_NE(ErrorOf([&] { LoadScenario(u); }).find(u + ": robot.drive.gain: unknown key"),
            std::string::npos);
  const std::string m = Write("modes.yaml", "modes: [pwm, gain, pwm]\n");
  EXPECT_EQ(ErrorOf([&] { LoadScenario(m); }), m + ": modes: duplicate mode 'pwm'");
}

// Every key the shipped scenarios use is a defined key (the list is complete).
void CollectKeys(const YAML::Node& n, const std::string& prefix, std::set<std::string>* out) {
  for (const auto& kv : n) {
    const std::string key = prefix + kv.first.as<std::string>();
    out->insert(key);
    if (kv.second.IsMap()) CollectKeys(kv.second, key + ".", out);
  }
}

TEST(ScenarioSettings, TheKeyListHoldsEveryKeyOfTheShippedScenarios) {
  std::set<std::string> defined;
  for (const KeyInfo& k : studies::ScenarioKeys()) defined.insert(k.key);
  int files = 0;
  for (const auto& e :
       fs::directory_iterator(std::string(PULSEVS_SOURCE_DIR) + "/assets/scenarios")) {
    std::set<std::string> used;
    CollectKeys(YAML::LoadFile(e.path().string()), "", &used);
    for (const std::string& k : used) EXPECT_TRUE(defined.count(k)) << e.path() << ": " << k;
    ++files;
  }
  EXPECT_GE(files, 5);
}

// The echo writes what the loader reads: a vision section written as JSON (YAML's flow
// syntax reads JSON) and loaded again gives the same settings.
TEST(ScenarioSettings, TheJsonEchoReadsBackToTheSameSection) {
  const std::string f = Write("vision.yaml",
                              "vision: {noise_sigma: 2.5, blur_sigma_px: 0.75, msaa: 4, seed: 7,\n"
                              "  egl_platform: surfaceless, occlude: {feature: 1, from_s: 0.5}}\n");
  const sim::ScenarioFile a = LoadScenario(f);
  const nlohmann::ordered_json j = sim::SettingsJson(*a.vision);
  const std::string g = Write("echo.yaml", "vision: " + j.dump() + "\n");
  const sim::ScenarioFile b = LoadScenario(g);
  EXPECT_EQ(sim::SettingsJson(*b.vision), j);
  EXPECT_EQ(b.vision->loop.formation, a.vision->loop.formation);
  EXPECT_EQ(b.vision->loop.occlude_feature, 1);
  EXPECT_EQ(j["egl_platform"], "surfaceless");
  EXPECT_FALSE(sim::SettingsJson(sim::VisionSection{}).contains("occlude"));  // none: not echoed
}

// A sweep axis sets one dotted key through its definition.
TEST(ScenarioSettings, NumbersAreReadAndSetByTheirDottedKey) {
  sim::ScenarioFile sc;
  sc.vision.emplace();
  EXPECT_EQ(settings::GetNumber(sc, "vision.noise_sigma"), 0.0);
  EXPECT_EQ(settings::SetNumber(&sc, "vision.noise_sigma", 2.5), "");
  EXPECT_EQ(sc.vision->loop.formation.noise_sigma, 2.5);
  EXPECT_EQ(settings::SetNumber(&sc, "vision.noise_sigma", 300),
            "expected a number in [0, 255] (gray levels), got 300");
  EXPECT_EQ(sc.vision->loop.formation.noise_sigma, 2.5);  // unchanged on a problem
  EXPECT_EQ(settings::SetNumber(&sc, "control.latency_frames", 1.5),
            "expected a whole number, got 1.5");
  EXPECT_EQ(settings::SetNumber(&sc, "control.latency_frames", 3), "");
  EXPECT_EQ(sc.options.latency_frames, 3);
  EXPECT_EQ(settings::SetNumber(&sc, "vision.occlude.from_s", 1), "");  // a section not in use
  EXPECT_NE(settings::SetNumber(&sc, "vision.target", 1), "");          // not a number
  EXPECT_FALSE(settings::GetNumber(sc, "vision.nois_sigma"));
  sc.vision.reset();
  EXPECT_NE(settings::SetNumber(&sc, "vision.noise_sigma", 1), "");  // no vision section
}

TEST(ScenarioSettings, EverySweepAxisIsANumericScenarioKey) {
  sim::ScenarioFile sc;
  sc.vision.emplace();
  for (const studies::GridAxis& axis : studies::kGridAxes) {
    EXPECT_TRUE(settings::GetNumber(sc, axis.scenario_key)) << axis.scenario_key;
  }
}

TEST(ScenarioSettings, ValidateReadsTheDefinitions) {
  renderer::ImageFormation f;
  EXPECT_EQ(f.Validate(), "");
  f.msaa_samples = 3;
  EXPECT_EQ(f.Validate(), "msaa: expected 0, 1, 2, 4 or 8 samples, got 3");
  f = {};
  f.blur_sigma_px = 21;
  EXPECT_EQ(f.Validate(), "blur_sigma_px: expected a number in [0, 20] (px), got 21");
}

TEST(EnumNames, EveryTableRoundTripsAndFrameStatusSharesVisionsNames) {
  for (const auto& n : EnumNames(control::Modulation{})) {
    EXPECT_EQ(ParseEnum<control::Modulation>(n.name), n.value);
  }
  EXPECT_EQ(EnumChoices<control::Modulation>(), "gain, pwm, pfm or pfm-grid");
  EXPECT_FALSE(ParseEnum<control::Modulation>("PWM"));
  for (const auto& n : EnumNames(vision::Status{})) {
    EXPECT_STREQ(NameOf(sim::FromVision(n.value)), n.name);
  }
  EXPECT_STREQ(NameOf(sim::FrameStatus::kDropped), "dropped");
  EXPECT_STREQ(NameOf(static_cast<control::Modulation>(99)), "?");
}

// docs/scenario-keys.md is what `pulsevs keys --format markdown` prints.
TEST(Keys, TheCheckedInKeyPageIsCurrent) {
  const std::string page =
      test::ReadFile(std::string(PULSEVS_SOURCE_DIR) + "/docs/scenario-keys.md");
  EXPECT_EQ(page, studies::KeysMarkdown())
      << "docs/scenario-keys.md is stale: build/bin/pulsevs keys --format markdown > "
         "docs/scenario-keys.md";
}

}  // namespace
}  // namespace pulsevs
