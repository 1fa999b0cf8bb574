#pragma once
// Every key of a scenario file and of a study file, from the settings' own definitions
// (core/settings.h): `pulsevs keys` and docs/scenario-keys.md.
#include <string>
#include <vector>

namespace pulsevs::studies {

struct KeyInfo {
  std::string key;            // dotted path from the file's top ("vision.noise_sigma")
  std::string type;           // "number", "integer", "boolean", "text", "one of a, b", ...
  std::string default_value;  // as a file would write it; "" for a section
  std::string range;          // "[0, 255]", "> 0", ""
  std::string unit;
  std::string doc;
};

// The scenario's keys in file order, sections included (type "section").
std::vector<KeyInfo> ScenarioKeys();
// The keys of a sweep study (`pulsevs sweep`) and of a vary study (`pulsevs vary`); the
// sweep's grid axes take their type, range and unit from the scenario key they vary.
std::vector<KeyInfo> SweepStudyKeys();
std::vector<KeyInfo> VaryStudyKeys();

// The three lists as a Markdown page (docs/scenario-keys.md) or one JSON object
// {"scenario": [...], "sweep": [...], "vary": [...]}.
std::string KeysMarkdown();
std::string KeysJson();

}  // namespace pulsevs::studies
