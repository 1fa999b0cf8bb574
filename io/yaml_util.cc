#include "io/yaml_util.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "io/file.h"
#include "io/text.h"

namespace pulsevs::io {
namespace {

std::string Show(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "null";
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

}  // namespace

bool ParseFiniteNumber(const std::string& text, double* out) {
  double v = 0.0;
  if (!YAML::convert<double>::decode(YAML::Node(text), v) || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

std::string ParseFiniteNumbers(const std::vector<std::string>& items, std::vector<double>* out) {
  std::vector<double> values;
  for (const std::string& item : items) {
    double v = 0.0;
    if (!ParseFiniteNumber(item, &v)) {
      std::string problem = "expected finite numbers, got ";
      if (item.empty()) return problem + "an empty item";
      problem += '\'';
      problem += item;
      problem += '\'';
      return problem;
    }
    values.push_back(v);
  }
  *out = std::move(values);
  return "";
}

namespace {

// Throws for a key that appears twice in one mapping, anywhere in the document (yaml-cpp
// keeps the first and drops the rest silently).
// The line where a second document starts (content after a "---" or "..." marker line
// that follows content), or 0. Found in the text: yaml-cpp 0.7's LoadAll can loop forever on
// malformed input (a fuzzer found one).
int SecondDocumentLine(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  bool content = false, ended = false;
  for (int n = 1; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    const bool marker = (line.rfind("---", 0) == 0 || line.rfind("...", 0) == 0) &&
                        (line.size() == 3 || line[3] == ' ' || line[3] == '\t');
    if (marker) {
      ended = ended || content;
      continue;
    }
    if (ended) return n;
    content = true;
  }
  return 0;
}

// Also bounds the nesting (an alias can make a document refer to itself).
constexpr int kMaxYamlDepth = 32;

// And the size: aliases can make a small file describe an enormous tree ("billion
// laughs"); every later read is bounded by this count.
constexpr long kMaxYamlNodes = 1000000;

void CheckNoDuplicateKeys(const YAML::Node& n, const std::string& file, const std::string& at,
                          long* nodes, int depth = 0) {
  if (++*nodes > kMaxYamlNodes) {
    throw InputError(file + ": more than " + std::to_string(kMaxYamlNodes) +
                     " YAML nodes (aliases expanding the document?)");
  }
  if (depth > kMaxYamlDepth) {
    throw InputError(file + ": " + at + ": nested deeper than " + std::to_string(kMaxYamlDepth) +
                     " levels (or an alias refers to itself)");
  }
  if (n.IsSequence()) {
    for (std::size_t i = 0; i < n.size(); ++i) {
      CheckNoDuplicateKeys(n[i], file, at + "[" + std::to_string(i) + "]", nodes, depth + 1);
    }
  }
  if (!n.IsMap()) return;
  std::vector<std::string> seen;
  for (const auto& kv : n) {
    const std::string k = kv.first.IsScalar() ? kv.first.Scalar() : Show(kv.first);
    const std::string where = at.empty() ? k : at + "." + k;
    if (std::find(seen.begin(), seen.end(), k) != seen.end()) {
      throw InputError(file + ": " + where + ": duplicate key (each key once per mapping)");
    }
    seen.push_back(k);
    CheckNoDuplicateKeys(kv.second, file, where, nodes, depth + 1);
  }
}

// "a.b.c" -> {a, b, c}; {} if any part is empty or has a character other than [A-Za-z0-9_].
std::vector<std::string> SplitDotted(const std::string& key) {
  std::vector<std::string> parts;
  std::string cur;
  for (std::size_t i = 0; i <= key.size(); ++i) {
    if (i == key.size() || key[i] == '.') {
      if (cur.empty()) return {};
      parts.push_back(cur);
      cur.clear();
    } else if (std::isalnum(static_cast<unsigned char>(key[i])) || key[i] == '_') {
      cur += key[i];
    } else {
      return {};
    }
  }
  return parts;
}

}  // namespace

YamlMap YamlMap::LoadFile(const std::string& path) {
  const std::string text = ReadRegularFile(path);
  if (const std::size_t bad = InvalidUtf8At(text); bad != std::string::npos) {
    const long line = 1 + std::count(text.begin(), text.begin() + bad, '\n');
    throw InputError(path + ":" + std::to_string(line) + ": " + Utf8Problem(text));
  }
  if (const int line = SecondDocumentLine(text); line > 0) {
    throw InputError(path + ":" + std::to_string(line) +
                     ": a second YAML document; expected one document");
  }
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(path + ": malformed YAML: " + e.what());
  }
  if (!root.IsMap()) throw InputError(path + ": expected a YAML mapping at the top level");
  long nodes = 0;
  CheckNoDuplicateKeys(root, path, "", &nodes);
  return YamlMap(root, path, "");
}

YamlMap YamlMap::LoadFile(const std::string& path, const Overrides& overrides) {
  YamlMap m = LoadFile(path);
  for (const auto& [key, text] : overrides) {
    const std::vector<std::string> parts = SplitDotted(key);
    if (parts.empty()) {
      throw InputError(path + ": override key '" + key +
                       "': expected a dotted path of keys such as robot.drive.mode");
    }
    const std::string bad =
        path + ": override " + key + ": '" + EscapeInvalidUtf8(text) + "': expected one YAML value";
    if (!Utf8Problem(text).empty() || SecondDocumentLine(text) > 0) throw InputError(bad);
    YAML::Node value;
    try {
      value = YAML::Load(text);
    } catch (const YAML::Exception&) {
      throw InputError(bad);
    }
    if (!value.IsDefined() || value.IsNull()) throw InputError(bad);
    long nodes = 0;
    CheckNoDuplicateKeys(value, path, key, &nodes);
    YAML::Node n = m.node_;
    for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
      YAML::Node next = n[parts[i]];
      if (next.IsDefined() && !next.IsNull() && !next.IsMap()) {
        throw InputError(path + ": override " + key + ": " + parts[i] +
                         " is not a mapping in the file");
      }
      if (!next.IsDefined() || next.IsNull()) n[parts[i]] = YAML::Node(YAML::NodeType::Map);
      n.reset(n[parts[i]]);  // (operator= would assign the value, not rebind)
    }
    n[parts.back()] = value;
  }
  return m;
}

YamlMap::YamlMap(YAML::Node node, std::string file, std::string path)
    : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {}

std::string YamlMap::Where(const std::string& key) const {
  return file_ + ": " + (path_.empty() ? key : path_ + "." + key);
}

void YamlMap::Fail(const std::string& key, const std::string& what) const {
  throw InputError(Where(key) + ": " + what);
}

bool YamlMap::Has(const std::string& key) const {
  return node_[key].IsDefined() && !node_[key].IsNull();
}

YAML::Node YamlMap::Require(const std::string& key) const {
  read_.push_back(key);
  YAML::Node n = node_[key];
  if (!n.IsDefined() || n.IsNull()) Fail(key, "missing required key");
  return n;
}

double YamlMap::GetDouble(const std::string& key) const {
  YAML::Node n = Require(key);
  double v = 0.0;
  if (!n.IsScalar() || !ParseFiniteNumber(n.Scalar(), &v)) {
    Fail(key, "expected a finite number, got " + Show(n));
  }
  return v;
}

double YamlMap::GetDouble(const std::string& key, double fallback) const {
  if (!Has(key)) {
    read_.push_back(key);
    return fallback;
  }
  return GetDouble(key);
}

int YamlMap::GetInt(const std::string& key) const {
  YAML::Node n = Require(key);
  long long v = 0;
  if (!n.IsScalar() || !YAML::convert<long long>::decode(n, v) || v < -2147483647LL ||
      v > 2147483647LL) {
    Fail(key, "expected an integer, got " + Show(n));
  }
  return static_cast<int>(v);
}

int YamlMap::GetInt(const std::string& key, int fallback) const {
  if (!Has(key)) {
    read_.push_back(key);
    return fallback;
  }
  return GetInt(key);
}

bool YamlMap::GetBool(const std::string& key, bool fallback) const {
  if (!Has(key)) {
    read_.push_back(key);
    return fallback;
  }
  YAML::Node n = Require(key);
  bool v = false;
  if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v)) {
    Fail(key, "expected true or false, got " + Show(n));
  }
  return v;
}

std::string YamlMap::GetString(const std::string& key) const {
  YAML::Node n = Require(key);
  if (!n.IsScalar()) Fail(key, "expected a string, got " + Show(n));
  return n.Scalar();
}

std::string YamlMap::GetString(const std::string& key, const std::string& fallback) const {
  if (!Has(key)) {
    read_.push_back(key);
    return fallback;
  }
  return GetString(key);
}

std::vector<double> YamlMap::GetDoubles(const std::string& key) const {
  YAML::Node n = Require(key);
  if (!n.IsSequence()) Fail(key, "expected a sequence of numbers, got " + Show(n));
  std::vector<std::string> items;
  for (const auto& e : n) {
    if (!e.IsScalar()) Fail(key, "expected finite numbers, got element " + Show(e));
    items.push_back(e.Scalar());
  }
  std::vector<double> out;
  const std::string problem = ParseFiniteNumbers(items, &out);
  if (!problem.empty()) Fail(key, problem);
  return out;
}

std::vector<std::string> YamlMap::GetStrings(const std::string& key) const {
  YAML::Node n = Require(key);
  std::vector<std::string> out;
  if (n.IsScalar()) return {n.Scalar()};
  if (!n.IsSequence()) Fail(key, "expected a sequence of strings, got " + Show(n));
  for (const auto& e : n) {
    if (!e.IsScalar()) Fail(key, "expected strings, got element " + Show(e));
    out.push_back(e.Scalar());
  }
  return out;
}

YamlMap YamlMap::GetMap(const std::string& key) const {
  YAML::Node n = Require(key);
  if (!n.IsMap()) Fail(key, "expected a mapping, got " + Show(n));
  return YamlMap(n, file_, path_.empty() ? key : path_ + "." + key);
}

std::vector<YamlMap> YamlMap::GetMaps(const std::string& key) const {
  YAML::Node n = Require(key);
  if (!n.IsSequence()) Fail(key, "expected a sequence of mappings, got " + Show(n));
  std::vector<YamlMap> out;
  for (std::size_t i = 0; i < n.size(); ++i) {
    const std::string sub =
        (path_.empty() ? key : path_ + "." + key) + "[" + std::to_string(i) + "]";
    if (!n[i].IsMap()) throw InputError(file_ + ": " + sub + ": expected a mapping");
    out.emplace_back(n[i], file_, sub);
  }
  return out;
}

YAML::Node YamlMap::GetNode(const std::string& key) const { return Require(key); }

void YamlMap::CheckNoUnknownKeys() const {
  for (const auto& kv : node_) {
    const std::string k = kv.first.as<std::string>();
    if (std::find(read_.begin(), read_.end(), k) == read_.end()) {
      Fail(k, "unknown key (value " + Show(kv.second) + ")");
    }
  }
}

}  // namespace pulsevs::io
