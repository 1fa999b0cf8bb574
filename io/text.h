#pragma once
// Text helpers: number formatting for machine-readable outputs (the shortest text that
// reads back to the same double, std::to_chars, so outputs are exact and byte-reproducible)
// and for messages, and the splitting of comma-separated command-line lists.
#include <charconv>
#include <cmath>
#include <string>
#include <vector>

namespace pulsevs::io {

inline std::string Num(double v) {
  if (!std::isfinite(v)) return "null";  // never NaN/inf in our outputs
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// A CSV field: Num(v), or empty where v has no finite value (never "nan" or "null").
inline std::string CsvField(double v) { return std::isfinite(v) ? Num(v) : std::string(); }

// "expected <what>, got <v>" (io::Num) for messages about a number.
inline std::string Expected(const std::string& what, double v) {
  std::string m = "expected ";
  m += what;
  m += ", got ";
  m += Num(v);
  return m;
}

// "a, b,c" -> {"a", "b", "c"}: the items between commas without their surrounding blanks.
// Empty items are kept ("a," -> {"a", ""}) so that a stray comma is an error of the
// caller's parser rather than silently dropped; "" -> {}.
inline std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> out;
  if (text.empty()) return out;
  const auto blank = [&text](std::size_t i) { return text[i] == ' ' || text[i] == '\t'; };
  for (std::size_t begin = 0;;) {
    std::size_t end = text.find(',', begin);
    if (end == std::string::npos) end = text.size();
    std::size_t first = begin, last = end;
    while (first < last && blank(first)) ++first;
    while (last > first && blank(last - 1)) --last;
    out.push_back(text.substr(first, last - first));
    if (end == text.size()) return out;
    begin = end + 1;
  }
}

}  // namespace pulsevs::io
