#include "sim/annotate.h"

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/error.h"

namespace pulsevs::sim {
namespace {

constexpr int kShift = 4;  // sub-pixel drawing: coordinates in 1/16 px

cv::Point Sub(const Eigen::Vector2d& p) {
  return cv::Point(static_cast<int>(std::lround(p.x() * (1 << kShift))),
                   static_cast<int>(std::lround(p.y() * (1 << kShift))));
}

// The buffer is RGB, so the colour goes in channel order r, g, b.
cv::Scalar Colour(Rgb c) { return cv::Scalar(c.r, c.g, c.b); }

cv::Mat View(Image8* img) { return cv::Mat(img->height, img->width, CV_8UC3, img->data.data()); }

}  // namespace

Annotation::Annotation(const Image8& gray) {
  PULSEVS_CHECK(gray.channels == 1);
  rgb_.Resize(gray.width, gray.height, 3);
  const cv::Mat in(gray.height, gray.width, CV_8UC1, const_cast<std::uint8_t*>(gray.data.data()));
  cv::Mat out = View(&rgb_);
  cv::cvtColor(in, out, cv::COLOR_GRAY2RGB);
}

void Annotation::Line(const Eigen::Vector2d& a, const Eigen::Vector2d& b, Rgb c) {
  cv::Mat m = View(&rgb_);
  cv::line(m, Sub(a), Sub(b), Colour(c), 1, cv::LINE_AA, kShift);
}

void Annotation::Cross(const Eigen::Vector2d& p, double half, Rgb c) {
  Line(p - Eigen::Vector2d(half, 0), p + Eigen::Vector2d(half, 0), c);
  Line(p - Eigen::Vector2d(0, half), p + Eigen::Vector2d(0, half), c);
}

void Annotation::XCross(const Eigen::Vector2d& p, double half, Rgb c) {
  Line(p - Eigen::Vector2d(half, half), p + Eigen::Vector2d(half, half), c);
  Line(p - Eigen::Vector2d(half, -half), p + Eigen::Vector2d(half, -half), c);
}

void Annotation::Square(const Eigen::Vector2d& p, double half, Rgb c) {
  cv::Mat m = View(&rgb_);
  cv::rectangle(m, Sub(p - Eigen::Vector2d(half, half)), Sub(p + Eigen::Vector2d(half, half)),
                Colour(c), 1, cv::LINE_AA, kShift);
}

void Annotation::Circle(const Eigen::Vector2d& centre, double radius, Rgb c) {
  cv::Mat m = View(&rgb_);
  cv::circle(m, Sub(centre), static_cast<int>(std::lround(radius * (1 << kShift))), Colour(c), 1,
             cv::LINE_AA, kShift);
}

void Annotation::Ellipse(const Eigen::Vector2d& centre, const Eigen::Vector2d& axes,
                         double angle_rad, Rgb c) {
  cv::Mat m = View(&rgb_);
  const cv::Size size(static_cast<int>(std::lround(axes.x() * (1 << kShift))),
                      static_cast<int>(std::lround(axes.y() * (1 << kShift))));
  cv::ellipse(m, Sub(centre), size, angle_rad * 180.0 / M_PI, 0.0, 360.0, Colour(c), 1, cv::LINE_AA,
              kShift);
}

void Annotation::Text(const Eigen::Vector2d& origin, const std::string& text, Rgb c) {
  cv::Mat m = View(&rgb_);
  cv::putText(m, text, cv::Point(static_cast<int>(origin.x()), static_cast<int>(origin.y())),
              cv::FONT_HERSHEY_SIMPLEX, 0.5, Colour(c), 1, cv::LINE_AA);
}

}  // namespace pulsevs::sim
