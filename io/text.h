#pragma once
// Number formatting for machine-readable outputs: the shortest text that reads back to
// the same double (std::to_chars), so outputs are exact and byte-reproducible.
#include <charconv>
#include <cmath>
#include <string>

namespace pulsevs::io {

inline std::string Num(double v) {
  if (!std::isfinite(v)) return "null";  // never NaN/inf in our outputs
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

}  // namespace pulsevs::io
