#include "studies/keys.h"

#include <nlohmann/json.hpp>
#include <optional>
#include <type_traits>

#include "core/enum_names.h"
#include "core/pose.h"
#include "core/settings.h"
#include "io/text.h"
#include "sim/scenario.h"
#include "studies/sweep_study.h"

namespace pulsevs::studies {
namespace {

std::string PoseText(const Pose& X) {
  const Eigen::Vector3d t = X.translation(), u = X.ThetaU();
  std::string s = "[";
  for (int k = 0; k < 6; ++k) {
    if (k > 0) s += ", ";
    s += io::Num(k < 3 ? t[k] : u[k - 3]);
  }
  return s + "]";
}

template <class T>
std::string TypeOf() {
  if constexpr (std::is_same_v<T, double>) {
    return "number";
  } else if constexpr (std::is_same_v<T, int> || std::is_same_v<T, std::uint64_t>) {
    return "integer";
  } else if constexpr (std::is_same_v<T, bool>) {
    return "boolean";
  } else if constexpr (std::is_same_v<T, std::string>) {
    return "text";
  } else if constexpr (std::is_enum_v<T>) {
    return "one of " + EnumChoices<T>();
  } else if constexpr (std::is_same_v<T, std::vector<double>>) {
    return "list of numbers";
  } else if constexpr (std::is_same_v<T, Pose> || std::is_same_v<T, std::optional<Pose>>) {
    return "pose [tx, ty, tz, rx, ry, rz] (m, θu rad)";
  } else {
    return "list of " + EnumChoices<typename T::value_type>();
  }
}

template <class T>
std::string DefaultOf(const T& v) {
  if constexpr (std::is_same_v<T, bool>) {
    return v ? "true" : "false";
  } else if constexpr (settings::kIsNumber<T>) {
    return io::Num(static_cast<double>(v));
  } else if constexpr (std::is_same_v<T, std::string>) {
    return v;
  } else if constexpr (std::is_enum_v<T>) {
    return NameOf(v);
  } else if constexpr (std::is_same_v<T, Pose>) {
    return PoseText(v);
  } else if constexpr (std::is_same_v<T, std::optional<Pose>>) {
    return v ? PoseText(*v) : "(none)";
  } else {
    std::string s = "[";
    for (const auto& e : v) {
      if (s.size() > 1) s += ", ";
      if constexpr (std::is_same_v<T, std::vector<double>>) {
        s += io::Num(e);
      } else {
        s += NameOf(e);
      }
    }
    return s + "]";
  }
}

// Lists every field with its definition; sections are listed and always entered (their
// defaults shown), optional ones with a default-constructed section.
class ListArchive {
 public:
  explicit ListArchive(std::vector<KeyInfo>* out) : out_(out) {}
  template <class T>
  void Visit(const settings::Field<T>& f) {
    KeyInfo k;
    k.key = path_.Of(f.key);
    k.type = TypeOf<T>();
    if (f.count) k.type += " (" + std::to_string(f.count) + ")";
    k.default_value = f.required ? "(required)" : DefaultOf(*f.value);
    k.range = f.bounds.Text();
    if (f.rule && k.range.empty()) k.range = "see description";
    k.unit = f.unit;
    k.doc = f.doc;
    out_->push_back(k);
  }
  template <class Body>
  void Section(const char* key, const char* doc, Body&& body, bool /*present*/ = true) {
    out_->push_back({path_.Of(key), "section", "", "", "", doc});
    path_.Within(key, [&] { body(this); });
  }
  template <class T>
  void Optional(const char* key, const char* doc, std::optional<T>* /*section*/) {
    T defaults;
    Section(key, doc, [&](auto* s) { defaults.Serialize(s); });
  }

 private:
  std::vector<KeyInfo>* out_;
  settings::KeyPath path_;
};

const KeyInfo* Find(const std::vector<KeyInfo>& keys, const std::string& key) {
  for (const KeyInfo& k : keys) {
    if (k.key == key) return &k;
  }
  return nullptr;
}

// A sweep axis: a list of values of one scenario key.
KeyInfo Axis(const std::vector<KeyInfo>& scenario, const char* grid_key, const char* key) {
  const KeyInfo* k = Find(scenario, key);
  return {std::string("grid.") + grid_key,
          "list of " + k->type + "s",
          std::string("[") + key + "]",
          k->range,
          k->unit,
          std::string("values of ") + key + " (" + k->doc + ")"};
}

std::string Cell(const std::string& s) {
  std::string out;
  for (char c : s) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}

void AppendTable(const std::vector<KeyInfo>& keys, std::string* md) {
  *md += "| key | type | default | range | unit | description |\n";
  *md += "|---|---|---|---|---|---|\n";
  for (const KeyInfo& k : keys) {
    *md += "| `" + k.key + "` | " + Cell(k.type) + " | " +
           (k.default_value.empty() ? "" : "`" + Cell(k.default_value) + "`") + " | " +
           Cell(k.range) + " | " + Cell(k.unit) + " | " + Cell(k.doc) + " |\n";
  }
}

nlohmann::ordered_json ToJson(const std::vector<KeyInfo>& keys) {
  nlohmann::ordered_json a = nlohmann::ordered_json::array();
  for (const KeyInfo& k : keys) {
    a.push_back({{"key", k.key},
                 {"type", k.type},
                 {"default", k.default_value},
                 {"range", k.range},
                 {"unit", k.unit},
                 {"description", k.doc}});
  }
  return a;
}

}  // namespace

std::vector<KeyInfo> ScenarioKeys() {
  std::vector<KeyInfo> keys;
  sim::ScenarioFile defaults;
  defaults.name = "unnamed";
  ListArchive a(&keys);
  defaults.Serialize(&a);
  return keys;
}

std::vector<KeyInfo> SweepStudyKeys() {
  const std::vector<KeyInfo> sc = ScenarioKeys();
  std::vector<KeyInfo> keys = {
      {"base", "text", "(required)", "", "", "the base scenario, relative to the study file"},
      {"grid", "section", "", "", "", "the axes; each absent axis keeps the base's value"},
      {"grid.cases", "list of paper cases [phi_xf, phi_yf, phi_z]", "[initial]", "[-360, 360]",
       "deg", "the initial poses (paper cases)"},
      {"grid.modes", "list of " + EnumChoices<control::Modulation>(), "[modes]", "", "",
       "run together in one experiment per grid point"},
  };
  for (const GridAxis& axis : kGridAxes) keys.push_back(Axis(sc, axis.key, axis.scenario_key));
  keys.push_back({"grid.seeds", "list of integers, or {first, count}", "[vision.seed]", ">= 0", "",
                  "the noise and drop seeds (innermost axis)"});
  keys.push_back({"max_time_s", "number", "(the base's run.max_time_s)", "(0, 100000]", "s",
                  "overrides the base's run.max_time_s"});
  return keys;
}

std::vector<KeyInfo> VaryStudyKeys() {
  return {
      {"base", "text (or varied under vary: base)", "(required)", "", "",
       "the base scenario, relative to the study file"},
      {"vary", "mapping of scenario keys to lists of values", "(required)", "", "",
       "every combination; the last key varies fastest; any key of the scenario table"},
      {"set", "mapping of scenario keys to values", "{}", "", "", "set in every variant"},
      {"table", "list of summary fields", "(a default set)", "", "", "the columns of table.md"},
  };
}

std::string KeysMarkdown() {
  std::string md =
      "# Scenario and study keys\n\n"
      "Generated by `pulsevs keys --format markdown` from the settings' definitions "
      "(each option struct's `Serialize`); a test fails when this file is stale.\n\n"
      "## Scenario files (`pulsevs run`, the base of every study)\n\n";
  AppendTable(ScenarioKeys(), &md);
  md += "\n## Sweep studies (`pulsevs sweep`)\n\n";
  AppendTable(SweepStudyKeys(), &md);
  md += "\n## Vary studies (`pulsevs vary`)\n\n";
  AppendTable(VaryStudyKeys(), &md);
  return md;
}

std::string KeysJson() {
  nlohmann::ordered_json j;
  j["scenario"] = ToJson(ScenarioKeys());
  j["sweep"] = ToJson(SweepStudyKeys());
  j["vary"] = ToJson(VaryStudyKeys());
  return j.dump(2) + "\n";
}

}  // namespace pulsevs::studies
