// A "marginal" PID for the activation tests: the paper rig's PID with kp
// scaled so that the loop is stable with one rig model and unstable with
// another (more negative magnet stiffness needs more proportional gain).
// Found by bisection on the closed-loop pole modulus at rest with the
// two-plane plant (the same plant the activation check uses); the tests then
// confirm the verdicts with the full check and, independently, on the
// simulated rig.
#pragma once

#include <cmath>
#include <optional>

#include "app/activation.hpp"
#include "numerics/design/checks.hpp"

namespace amb::testing {

inline design::rotor::Controller scaled_paper_pid(double kp_scale) {
  design::rotor::Controller f;
  f.kind = "pid";
  f.name = "PID kp x" + std::to_string(kp_scale);
  f.pid = design::rotor::paper_rig_pid();
  for (auto& p : f.pid) p.kp *= kp_scale;
  return f;
}

inline bool stable_at_rest(const app::RigProfile& profile, double kp_scale) {
  const auto plant = design::rotor::plant_at_speed(profile.fem(), profile.loop, 0.0, profile.basis_modes);
  return design::closed_loop_stability(plant, app::two_plane_controller(scaled_paper_pid(kp_scale), 2)).stable;
}

/// Smallest kp scale in (lo, hi] that is stable at rest on `profile`, to 1e-3.
inline double min_stable_kp_scale(const app::RigProfile& profile, double lo = 0.02, double hi = 1.0) {
  for (int i = 0; i < 20; ++i) {
    const double mid = 0.5 * (lo + hi);
    (stable_at_rest(profile, mid) ? hi : lo) = mid;
  }
  return hi;
}

/// A kp scale stable at rest on `good`, unstable on `bad`: 3 % below the
/// threshold of `bad`, i.e. as far from `good`'s threshold as possible, so
/// that on `good` the sensitivity peak stays out of zone D (near a stability
/// threshold it grows without bound). nullopt when `bad` needs no more gain.
inline std::optional<double> marginal_kp_scale(const app::RigProfile& good, const app::RigProfile& bad) {
  const double g = min_stable_kp_scale(good), b = min_stable_kp_scale(bad);
  if (!(0.97 * b > g * 1.02)) return std::nullopt;
  return 0.97 * b;
}

}  // namespace amb::testing
