#pragma once
// The two clocks of the loop: the control period Ts (gain switching, integration grid)
// and the vision period T̄ (pose measurements), T̄ = M·Ts with M a positive integer.
#include <string>

#include "core/settings.h"

namespace pulsevs::control {

struct TimeBase {
  double ts = 0.002;    // control period Ts, s
  double tbar = 0.040;  // vision period T̄, s

  // Empty when valid; otherwise names the value and what was expected.
  std::string Validate() const;
  // M = T̄/Ts (requires a valid time base).
  int TicksPerPeriod() const;

  // The scenario's `time:` keys (core/settings.h).
  template <class Archive>
  void Serialize(Archive* a) {
    a->Visit(settings::Setting("ts", &ts).Above(0).Unit("s").Doc(
        "control period Ts: gain switching and the integration grid"));
    a->Visit(settings::Setting("tbar", &tbar)
                 .Above(0)
                 .Unit("s")
                 .Doc("vision period T̄ (a pose every T̄), an integer multiple of ts"));
  }
};

}  // namespace pulsevs::control
