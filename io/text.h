#pragma once
// Text helpers: number formatting for machine-readable outputs (the shortest text that
// reads back to the same double, std::to_chars, so outputs are exact and byte-reproducible)
// and for messages, the splitting of comma-separated command-line lists, and UTF-8 checks
// (every output is UTF-8: JSON cannot hold other bytes, so they are refused at the input).
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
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

// A CSV field of text: as is, or quoted (RFC 4180, "" for ") when it holds a comma, a quote
// or a newline.
inline std::string CsvField(std::string_view t) {
  if (t.find_first_of(",\"\n") == std::string_view::npos) return std::string(t);
  std::string q = "\"";
  for (char c : t) {
    q += c;
    if (c == '"') q += '"';
  }
  q += '"';
  return q;
}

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

// The offset of the first byte of `s` that is not part of well-formed UTF-8 (RFC 3629: no
// overlong forms, no surrogates, nothing above U+10FFFF), or npos if all of `s` is.
inline std::size_t InvalidUtf8At(std::string_view s) {
  const auto byte = [&s](std::size_t i) { return static_cast<std::uint8_t>(s[i]); };
  for (std::size_t i = 0; i < s.size();) {
    const std::uint8_t b = byte(i);
    int len = 0;
    std::uint8_t lo = 0x80, hi = 0xBF;  // the allowed range of the second byte
    if (b < 0x80) {
      ++i;
      continue;
    } else if (b >= 0xC2 && b <= 0xDF) {
      len = 2;
    } else if (b >= 0xE0 && b <= 0xEF) {
      len = 3;
      if (b == 0xE0) lo = 0xA0;  // overlong
      if (b == 0xED) hi = 0x9F;  // surrogates
    } else if (b >= 0xF0 && b <= 0xF4) {
      len = 4;
      if (b == 0xF0) lo = 0x90;  // overlong
      if (b == 0xF4) hi = 0x8F;  // above U+10FFFF
    } else {
      return i;
    }
    if (i + len > s.size() || byte(i + 1) < lo || byte(i + 1) > hi) return i;
    for (int k = 2; k < len; ++k) {
      if (byte(i + k) < 0x80 || byte(i + k) > 0xBF) return i;
    }
    i += len;
  }
  return std::string_view::npos;
}

// `s` for a message: valid UTF-8 kept, every other byte as \xHH (so that the message itself
// is printable and names the bytes).
inline std::string EscapeInvalidUtf8(std::string_view s) {
  std::string out;
  while (!s.empty()) {
    const std::size_t bad = InvalidUtf8At(s);
    out.append(s.substr(0, bad));
    if (bad == std::string_view::npos) break;
    char hex[8];
    std::snprintf(hex, sizeof hex, "\\x%02X",
                  static_cast<unsigned>(static_cast<std::uint8_t>(s[bad])));
    out += hex;
    s.remove_prefix(bad + 1);
  }
  return out;
}

// "" if `s` is UTF-8, else "invalid UTF-8 byte 0xHH at offset N; expected UTF-8 text".
inline std::string Utf8Problem(std::string_view s) {
  const std::size_t bad = InvalidUtf8At(s);
  if (bad == std::string_view::npos) return "";
  char msg[96];
  std::snprintf(msg, sizeof msg, "invalid UTF-8 byte 0x%02X at offset %zu; expected UTF-8 text",
                static_cast<unsigned>(static_cast<std::uint8_t>(s[bad])), bad);
  return msg;
}

}  // namespace pulsevs::io
