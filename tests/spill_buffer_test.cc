// core/spill_buffer.h: bytes kept in memory up to a bound, the rest in a temporary file, read
// back exactly, whatever the sizes of the writes and reads against the bound.
#include "core/spill_buffer.h"

#include <gtest/gtest.h>

#include <string>

namespace pulsevs {
namespace {

std::string Pattern(std::size_t n) {
  std::string s(n, '\0');
  for (std::size_t i = 0; i < n; ++i) s[i] = static_cast<char>((i * 131 + 7) % 251);
  return s;
}

TEST(SpillBuffer, ReadsBackExactlyAcrossTheMemoryBound) {
  for (std::size_t bound : {0, 1, 7, 64, 1000}) {
    SCOPED_TRACE(bound);
    const std::string data = Pattern(3001);
    SpillBuffer b(bound);
    for (std::size_t at = 0; at < data.size();) {  // writes of 1..13 bytes
      const std::size_t n = std::min<std::size_t>(1 + at % 13, data.size() - at);
      b.Append(data.data() + at, n);
      at += n;
    }
    EXPECT_EQ(b.size(), data.size());
    for (int pass = 0; pass < 2; ++pass) {  // Rewind reads it all again
      b.Rewind();
      std::string back(data.size(), '\0');
      for (std::size_t at = 0; at < back.size(); at += 5) {  // reads of 5 bytes, then the rest
        ASSERT_TRUE(b.Read(&back[at], std::min<std::size_t>(5, back.size() - at)));
      }
      EXPECT_EQ(back, data);
      char extra;
      EXPECT_FALSE(b.Read(&extra, 1));
    }
    std::string all;
    b.ForEach([&](const char* p, std::size_t n) { all.append(p, n); });
    EXPECT_EQ(all, data);
    b.Append("xy", 2);  // appending goes on after a ForEach
    all.clear();
    b.ForEach([&](const char* p, std::size_t n) { all.append(p, n); });
    EXPECT_EQ(all, data + "xy");
  }
}

}  // namespace
}  // namespace pulsevs
