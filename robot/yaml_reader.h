#pragma once
// Private to robot/*.cc: typed reads from robot.yaml with one-line InputError messages
// "FILE: KEY: VALUE: what was expected". (robot/ depends on core only, so it reads yaml-cpp
// itself instead of through io/.)
#include <yaml-cpp/yaml.h>

#include <string>
#include <vector>

namespace pulsevs::robot {

class YamlReader {
 public:
  // Throws InputError if the file cannot be read or parsed or is not a mapping.
  static YamlReader Load(const std::string& file);
  YamlReader(YAML::Node node, std::string file, std::string path);

  bool Has(const std::string& key) const;
  double Number(const std::string& key) const;  // finite
  double Positive(const std::string& key) const;
  double NonNegative(const std::string& key) const;
  std::string String(const std::string& key) const;
  std::vector<double> Numbers(const std::string& key, int size) const;  // size < 0: any
  YamlReader Map(const std::string& key) const;
  std::vector<YamlReader> Maps(const std::string& key) const;
  // Throws for the first key that was never read.
  void CheckNoUnknownKeys() const;

  std::string Key(const std::string& key) const;
  [[noreturn]] void Fail(const std::string& key, const std::string& what) const;
  const std::string& file() const { return file_; }

 private:
  YAML::Node Get(const std::string& key) const;
  YAML::Node node_;
  std::string file_, path_;
  mutable std::vector<std::string> read_;
};

}  // namespace pulsevs::robot
