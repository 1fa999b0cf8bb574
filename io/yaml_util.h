#pragma once
// Typed, validated reads from YAML documents. Every error is a one-line InputError that
// names the file, the key path and the offending value, and says what was expected.
#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

#include "core/error.h"

namespace pulsevs::io {

// A YAML mapping being read, with the file name and key path used in error messages.
// Keys are consumed as they are read; CheckNoUnknownKeys() then rejects the rest.
class YamlMap {
 public:
  // Loads `path`; throws InputError if it cannot be read or parsed or is not a mapping.
  static YamlMap LoadFile(const std::string& path);
  YamlMap(YAML::Node node, std::string file, std::string path);

  bool Has(const std::string& key) const;
  double GetDouble(const std::string& key) const;
  double GetDouble(const std::string& key, double fallback) const;
  int GetInt(const std::string& key) const;
  int GetInt(const std::string& key, int fallback) const;
  bool GetBool(const std::string& key, bool fallback) const;
  std::string GetString(const std::string& key) const;
  std::string GetString(const std::string& key, const std::string& fallback) const;
  std::vector<double> GetDoubles(const std::string& key) const;
  std::vector<std::string> GetStrings(const std::string& key) const;
  YamlMap GetMap(const std::string& key) const;
  // Elements of a sequence of mappings.
  std::vector<YamlMap> GetMaps(const std::string& key) const;
  // The raw node (for sequences of sequences etc.); marks the key as read.
  YAML::Node GetNode(const std::string& key) const;

  // Throws InputError naming the first key that was never read.
  void CheckNoUnknownKeys() const;

  // "<file>: <path.key>" for messages.
  std::string Where(const std::string& key) const;
  [[noreturn]] void Fail(const std::string& key, const std::string& what) const;
  const std::string& file() const { return file_; }

 private:
  YAML::Node Require(const std::string& key) const;
  YAML::Node node_;
  std::string file_;
  std::string path_;
  mutable std::vector<std::string> read_;
};

}  // namespace pulsevs::io
