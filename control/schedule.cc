#include "control/schedule.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <sstream>

#include "core/error.h"

namespace pulsevs::control {

std::string ModesProblem(const std::vector<Modulation>& modes) {
  for (auto it = modes.begin(); it != modes.end(); ++it) {
    if (std::find(modes.begin(), it, *it) != it) {
      return std::string("duplicate mode '") + NameOf(*it) + "'";
    }
  }
  return modes.empty() ? "expected at least one mode" : "";
}

std::string ParseModes(const std::vector<std::string>& names, std::vector<Modulation>* out) {
  std::vector<Modulation> modes;
  for (const std::string& name : names) {
    const std::optional<Modulation> parsed = ParseEnum<Modulation>(name);
    const Modulation m = parsed.value_or(Modulation::kGain);
    std::string problem;
    if (name.empty()) {
      problem = "expected " + EnumChoices<Modulation>() + ", got an empty item";
    } else if (!parsed) {
      problem = "expected " + EnumChoices<Modulation>() + ", got '";
      problem += name;
      problem += "'";
    } else if (std::find(modes.begin(), modes.end(), m) != modes.end()) {
      problem = "duplicate mode '";
      problem += name;
      problem += "'";
    }
    if (!problem.empty()) return problem;
    modes.push_back(m);
  }
  if (modes.empty()) return "expected at least one mode";
  *out = std::move(modes);
  return "";
}

ChannelSchedule::ChannelSchedule(Modulation mode, double amplitude, int pulses,
                                 int ticks_per_period, double ts)
    : mode_(mode), n_(pulses), m_(ticks_per_period), ts_(ts), on_gain_(amplitude) {
  if (!(std::isfinite(amplitude) && amplitude > 0.0) || m_ < 1 || n_ < 1 || n_ > m_ ||
      !(std::isfinite(ts) && ts > 0.0)) {
    std::ostringstream os;
    os << "gain schedule: need amplitude > 0, 1 <= pulses <= ticks per period, ts > 0; got "
       << "amplitude=" << amplitude << " pulses=" << pulses
       << " ticks_per_period=" << ticks_per_period << " ts=" << ts;
    throw InputError(os.str());
  }
  const double tbar = m_ * ts_;
  if (n_ == m_) {
    on_.push_back({0.0, tbar});  // duty 1: never modulated
    return;
  }
  switch (mode_) {
    case Modulation::kGain:
      on_gain_ = amplitude * duty();
      on_.push_back({0.0, tbar});
      break;
    case Modulation::kPwm:
      on_.push_back({0.0, n_ * ts_});
      break;
    case Modulation::kPfm:
      for (int k = 0; k < n_; ++k) {
        const double b = k * tbar / n_;
        on_.push_back({b, b + ts_});
      }
      break;
    case Modulation::kPfmGrid:
      for (int k = 0; k < n_; ++k) {
        const int slot = (k * m_) / n_;
        on_.push_back({slot * ts_, (slot + 1) * ts_});
      }
      break;
  }
}

double ChannelSchedule::GainAt(double t) const {
  for (const Interval& iv : on_) {
    if (t >= iv.begin && t < iv.end) return on_gain_;
  }
  return 0.0;
}

double ChannelSchedule::MeanGain() const {
  double on_time = 0.0;
  for (const Interval& iv : on_) on_time += iv.end - iv.begin;
  return on_gain_ * on_time / (m_ * ts_);
}

}  // namespace pulsevs::control
