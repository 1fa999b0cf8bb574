#include "control/plant.h"

namespace pulsevs::control {

void FreeFlyingCamera::Reset(const Pose& X_CsC0) {
  X_ = X_CsC0;
  for (Cached& c : cache_) c.tau = -1.0;
  next_ = 0;
}

PlantFault FreeFlyingCamera::Advance(const Eigen::Vector3d& v, const Eigen::Vector3d& w,
                                     double tau) {
  for (const Cached& c : cache_) {
    if (c.tau == tau && c.v == v && c.w == w) {
      X_ = X_ * c.E;
      return PlantFault::kNone;
    }
  }
  Cached& c = cache_[next_];
  next_ = (next_ + 1) % kCacheSize;
  c.v = v;
  c.w = w;
  c.tau = tau;
  c.E = Pose::Exp(v, w, tau);
  X_ = X_ * c.E;
  return PlantFault::kNone;
}

}  // namespace pulsevs::control
