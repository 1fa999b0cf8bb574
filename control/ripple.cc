#include "control/ripple.h"

#include <algorithm>
#include <stdexcept>

#include "core/error.h"

namespace pulsevs::control {

void RippleAccumulator::Add(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  if (!a.allFinite() || !b.allFinite()) return;
  const double d = (a - b).norm();
  ++samples_;
  sum_ += d;
  delta_ = std::max(delta_, d);
}

RippleIndices RippleAccumulator::Result(double divisor) const {
  PULSEVS_CHECK(divisor > 0.0);
  RippleIndices r;
  r.samples = samples_;
  r.delta = delta_;
  r.epsilon = sum_ / divisor;
  return r;
}

RippleIndices Ripple(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b,
                     double divisor) {
  RippleAccumulator acc;
  const std::size_t n = std::min(a.size(), b.size());
  for (std::size_t i = 0; i < n; ++i) acc.Add(a[i], b[i]);
  return acc.Result(divisor);
}

CentreLog::CentreLog(std::size_t memory_entries) : memory_entries_(memory_entries) {}

CentreLog::~CentreLog() {
  if (spill_ != nullptr) std::fclose(spill_);
}

void CentreLog::Append(const Eigen::Vector2d& p) {
  if (head_.size() < memory_entries_) {
    head_.push_back(p);
  } else {
    if (spill_ == nullptr) {
      spill_ = std::tmpfile();
      if (spill_ == nullptr) throw std::runtime_error("cannot create a temporary file");
    }
    const double xy[2] = {p.x(), p.y()};
    if (std::fwrite(xy, sizeof xy, 1, spill_) != 1) {
      throw std::runtime_error("cannot write a temporary file");
    }
  }
  ++size_;
}

void CentreLog::Rewind() {
  read_ = 0;
  reading_spill_ = false;
}

bool CentreLog::Next(Eigen::Vector2d* p) {
  if (read_ >= size_) return false;
  if (read_ < head_.size()) {
    *p = head_[read_++];
    return true;
  }
  if (!reading_spill_) {
    std::fflush(spill_);
    std::rewind(spill_);
    reading_spill_ = true;
  }
  double xy[2];
  if (std::fread(xy, sizeof xy, 1, spill_) != 1) return false;
  *p = Eigen::Vector2d(xy[0], xy[1]);
  ++read_;
  return true;
}

}  // namespace pulsevs::control
