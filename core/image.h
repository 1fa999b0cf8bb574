#pragma once
// A plain 8-bit image buffer shared by the renderer (producer) and vision (consumer), so
// that neither depends on the other's libraries. Row-major, top row first, pixel (0, 0)
// is the top-left pixel whose centre is at (0, 0) in OpenCV's convention.
#include <cstdint>
#include <vector>

namespace pulsevs {

struct Image8 {
  int width = 0;
  int height = 0;
  int channels = 1;                // 1 = gray, 3 = RGB
  std::vector<std::uint8_t> data;  // width * height * channels bytes

  void Resize(int w, int h, int c = 1) {
    width = w;
    height = h;
    channels = c;
    data.resize(static_cast<std::size_t>(w) * h * c);
  }
  std::uint8_t* row(int y) { return data.data() + static_cast<std::size_t>(y) * width * channels; }
  const std::uint8_t* row(int y) const {
    return data.data() + static_cast<std::size_t>(y) * width * channels;
  }
};

}  // namespace pulsevs
