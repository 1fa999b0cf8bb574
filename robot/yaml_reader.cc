#include "robot/yaml_reader.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace pulsevs::robot {
namespace {

std::string Shown(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "(missing)";
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

}  // namespace

YamlReader YamlReader::Load(const std::string& file) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(file);
  } catch (const YAML::BadFile&) {
    throw InputError(file + ": cannot read the file");
  } catch (const YAML::Exception& e) {
    throw InputError(file + ": malformed YAML: " + e.what());
  }
  if (!root.IsMap()) throw InputError(file + ": expected a mapping at the top level");
  return YamlReader(root, file, "");
}

YamlReader::YamlReader(YAML::Node node, std::string file, std::string path)
    : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {}

std::string YamlReader::Key(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

void YamlReader::Fail(const std::string& key, const std::string& what) const {
  std::string m = file_;
  m += ": ";
  m += Key(key);
  m += ": ";
  m += Shown(node_[key]);
  m += ": ";
  m += what;
  throw InputError(m);
}

bool YamlReader::Has(const std::string& key) const {
  return node_[key].IsDefined() && !node_[key].IsNull();
}

YAML::Node YamlReader::Get(const std::string& key) const {
  read_.push_back(key);
  if (!Has(key)) Fail(key, "expected a value (the key is required)");
  return node_[key];
}

double YamlReader::Number(const std::string& key) const {
  const YAML::Node n = Get(key);
  double v = 0.0;
  if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v)) {
    Fail(key, "expected a finite number");
  }
  return v;
}

double YamlReader::Positive(const std::string& key) const {
  const double v = Number(key);
  if (!(v > 0.0)) Fail(key, "expected a number > 0");
  return v;
}

double YamlReader::NonNegative(const std::string& key) const {
  const double v = Number(key);
  if (!(v >= 0.0)) Fail(key, "expected a number >= 0");
  return v;
}

std::string YamlReader::String(const std::string& key) const {
  const YAML::Node n = Get(key);
  if (!n.IsScalar() || n.Scalar().empty()) Fail(key, "expected a non-empty string");
  return n.Scalar();
}

std::vector<double> YamlReader::Numbers(const std::string& key, int size) const {
  const YAML::Node n = Get(key);
  const std::string want = size < 0
                               ? "expected a list of finite numbers"
                               : "expected a list of " + std::to_string(size) + " finite numbers";
  if (!n.IsSequence() || (size >= 0 && static_cast<int>(n.size()) != size)) Fail(key, want);
  std::vector<double> out;
  for (const YAML::Node& e : n) {
    double v = 0.0;
    if (!e.IsScalar() || !YAML::convert<double>::decode(e, v) || !std::isfinite(v)) {
      Fail(key, want);
    }
    out.push_back(v);
  }
  return out;
}

YamlReader YamlReader::Map(const std::string& key) const {
  const YAML::Node n = Get(key);
  if (!n.IsMap()) Fail(key, "expected a mapping");
  return YamlReader(n, file_, Key(key));
}

std::vector<YamlReader> YamlReader::Maps(const std::string& key) const {
  const YAML::Node n = Get(key);
  if (!n.IsSequence() || n.size() == 0) Fail(key, "expected a non-empty list of mappings");
  std::vector<YamlReader> out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string where = Key(key) + "[" + std::to_string(i) + "]";
    if (!n[i].IsMap()) {
      throw InputError(file_ + ": " + where + ": " + Shown(n[i]) + ": expected a mapping");
    }
    out.emplace_back(n[i], file_, where);
  }
  return out;
}

void YamlReader::CheckNoUnknownKeys() const {
  for (const auto& kv : node_) {
    const std::string k = kv.first.as<std::string>();
    if (std::find(read_.begin(), read_.end(), k) == read_.end()) {
      throw InputError(file_ + ": " + Key(k) + ": " + Shown(kv.second) +
                       ": unknown key (misspelt?)");
    }
  }
}

}  // namespace pulsevs::robot
