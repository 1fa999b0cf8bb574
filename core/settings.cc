#include "core/settings.h"

#include <charconv>

namespace pulsevs::settings {

std::string NumberText(double x) {
  if (!std::isfinite(x)) return std::isnan(x) ? "nan" : (x > 0 ? "inf" : "-inf");
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

std::string Bounds::Text() const {
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && has_hi) {
    return std::string(lo_open ? "(" : "[") + NumberText(lo) + ", " + NumberText(hi) +
           (hi_open ? ")" : "]");
  }
  if (has_lo) return std::string(lo_open ? "> " : ">= ") + NumberText(lo);
  if (has_hi) return std::string(hi_open ? "< " : "<= ") + NumberText(hi);
  return "";
}

std::string ExpectedText(const char* expect, const Bounds& b, const char* unit, bool integer) {
  if (expect != nullptr) return expect;
  std::string s = integer ? "a whole number" : "a number";
  if (!b.Any()) {
    const bool has_lo = std::isfinite(b.lo), has_hi = std::isfinite(b.hi);
    s += has_lo && has_hi ? " in " : " ";
    s += b.Text();
  }
  if (unit != nullptr && *unit != '\0') {
    s += " (";
    s += unit;
    s += ")";
  }
  return s;
}

}  // namespace pulsevs::settings
