// The spin speed of the simulated rig over time.
//
// Either a configured profile (piecewise linear in time through breakpoints:
// constant speed, run-up and run-down ramps; held after the last point), or
// the drive following the loop's speed command with an acceleration limit.
// The plant engines take the speed at both ends of a tick and treat it as a
// linear ramp in between, which is exact for the profile (breakpoints are
// snapped to ticks when the engines evaluate them) and for the rate-limited
// drive.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "rt/core/error.hpp"

namespace amb::plant {

struct SpeedPoint {
  double t_s = 0.0;
  double speed_rad_s = 0.0;
};

struct SpeedProfileConfig {
  enum class Source { kProfile, kCommand } source = Source::kProfile;
  std::vector<SpeedPoint> points;       ///< kProfile: t ascending; empty = standstill
  double max_accel_rad_s2 = 100.0;      ///< kCommand: drive acceleration limit
};

class SpeedProfile {
 public:
  SpeedProfile() = default;
  explicit SpeedProfile(const SpeedProfileConfig& c) : cfg_(c) {
    for (size_t i = 0; i < c.points.size(); ++i) {
      const std::string f = "/points/" + std::to_string(i);
      if (!std::isfinite(c.points[i].t_s) || (i > 0 && !(c.points[i].t_s > c.points[i - 1].t_s)))
        throw ConfigError(f + "/t_s", "times must be finite and strictly ascending");
      if (!(c.points[i].speed_rad_s >= 0) || !std::isfinite(c.points[i].speed_rad_s))
        throw ConfigError(f + "/speed_rad_s", "must be finite and >= 0");
    }
    if (!(c.max_accel_rad_s2 > 0)) throw ConfigError("/max_accel_rad_s2", "must be > 0");
  }
  [[nodiscard]] bool follows_command() const noexcept { return cfg_.source == SpeedProfileConfig::Source::kCommand; }

  /// Profile speed at t (kProfile). Binary search: no state, no allocation.
  [[nodiscard]] double at(double t) const noexcept {
    const auto& p = cfg_.points;
    if (p.empty()) return 0.0;
    if (t <= p.front().t_s) return p.front().speed_rad_s;
    if (t >= p.back().t_s) return p.back().speed_rad_s;
    const auto it = std::upper_bound(p.begin(), p.end(), t, [](double v, const SpeedPoint& q) { return v < q.t_s; });
    const auto& b = *it;
    const auto& a = *(it - 1);
    return a.speed_rad_s + (b.speed_rad_s - a.speed_rad_s) * (t - a.t_s) / (b.t_s - a.t_s);
  }
  /// kCommand: the drive's speed one tick later.
  [[nodiscard]] double follow(double speed, double command, double ts) const noexcept {
    const double dv = cfg_.max_accel_rad_s2 * ts;
    return speed + std::clamp(command - speed, -dv, dv);
  }

 private:
  SpeedProfileConfig cfg_;
};

}  // namespace amb::plant
