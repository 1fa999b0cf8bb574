#pragma once
// Frames annotated for people: an RGB copy of a gray frame with anti-aliased, sub-pixel
// marks drawn over it (OpenCV). The one annotator of the project: the loop's image dumps
// and `pulsevs render --overlay` draw with it. Coordinates are pixels, OpenCV convention
// (the centre of pixel (0, 0) at (0, 0)).
#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "core/image.h"

namespace pulsevs::sim {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
};

class Annotation {
 public:
  explicit Annotation(const Image8& gray);  // 1-channel input

  void Line(const Eigen::Vector2d& a, const Eigen::Vector2d& b, Rgb c);
  void Cross(const Eigen::Vector2d& p, double half, Rgb c);   // '+'
  void XCross(const Eigen::Vector2d& p, double half, Rgb c);  // 'x'
  void Square(const Eigen::Vector2d& p, double half, Rgb c);
  void Circle(const Eigen::Vector2d& centre, double radius, Rgb c);
  // Semi-axes (a, b) along the directions at angle_rad and angle_rad + π/2.
  void Ellipse(const Eigen::Vector2d& centre, const Eigen::Vector2d& axes, double angle_rad, Rgb c);
  // A one-line label, its baseline starting at `origin`.
  void Text(const Eigen::Vector2d& origin, const std::string& text, Rgb c);

  const Image8& image() const { return rgb_; }  // 3 channels, RGB

 private:
  Image8 rgb_;
};

}  // namespace pulsevs::sim
