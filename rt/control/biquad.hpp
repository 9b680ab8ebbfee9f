// Second-order filter sections on the PID's measurement: notch, low-pass and
// a general (phase-shaping) section.
//
// Why: on a flexible AMB rotor a decentralised PID often needs a notch at a
// bending mode it must leave alone (or must not destabilise), or a
// second-order low-pass against spillover above its bandwidth. The filter
// sits on the sensed displacement of one axis, before the PID:
//   y_f = F_1(F_2(... F_n(y))),   PID runs on y_f.
// All filters here have DC gain 1, so the static position (and the integral
// that carries the static load) is unchanged.
//
// Continuous prototypes (w = 2 pi frequency_hz, zeta = damping):
//   notch     F(s) = (s^2 + 2 zeta g w s + w^2) / (s^2 + 2 zeta w s + w^2),
//             g = 10^(-depth_db / 20): |F(jw)| = g at the centre, the -3 dB
//             width is about 2 zeta frequency_hz for a deep notch;
//   low-pass  F(s) = w^2 / (s^2 + 2 zeta w s + w^2);
//   biquad    F(s) = (w / wz)^2 (s^2 + 2 zeta_z wz s + wz^2) / (s^2 + 2 zeta w s + w^2),
//             wz = 2 pi zero_frequency_hz, zeta_z = zero_damping: zeros and
//             poles placed apart give phase lag (zeros above the poles) or
//             lead (below) around them, the "phase-shifting" section used to
//             phase-stabilise a flexible mode; zeros on the poles give 1.
// Discretised by Tustin with pre-warping at w, s = K (z - 1)/(z + 1),
// K = w / tan(w T / 2), so the discrete notch sits exactly at frequency_hz.
// The discrete section is run in direct form II transposed:
//   y  = b0 x + s1
//   s1 = b1 x - a1 y + s2
//   s2 = b2 x - a2 y
// and numerics/design/pid.hpp builds its LTI model from the same b, a with
// the states (s1, s2), so the design PID and the RT PID are one recursion.
#pragma once

#include <array>
#include <cmath>
#include <string>

#include "rt/core/error.hpp"
#include "rt/core/units.hpp"

namespace amb::control {

/// Filter sections per axis (fixed so that the RT state has no heap).
inline constexpr int kMaxFilters = 4;

enum class FilterType { kNotch, kLowPass, kBiquad };

/// What a user writes down for one section.
struct FilterSpec {
  FilterType type = FilterType::kNotch;
  double frequency_hz = 100.0;  ///< notch centre / low-pass corner, 0 < f < Nyquist
  double damping = 0.1;         ///< zeta of the poles, 0 < zeta <= 10
  double depth_db = 40.0;       ///< notch only: attenuation at the centre, 0 < depth <= 200 dB
  double zero_frequency_hz = 100.0;  ///< biquad only: frequency of the zeros, 0 < f < Nyquist
  double zero_damping = 0.1;         ///< biquad only: zeta of the zeros, 0 <= zeta <= 10
  bool operator==(const FilterSpec&) const = default;
};

/// (n2 s^2 + n1 s + n0) / (s^2 + d1 s + d0).
struct ContinuousBiquad {
  double n2 = 0, n1 = 0, n0 = 1, d1 = 0, d0 = 1;
};

/// Discrete section, a0 = 1.
struct Biquad {
  double b0 = 1, b1 = 0, b2 = 0, a1 = 0, a2 = 0;
  bool operator==(const Biquad&) const = default;
};

struct BiquadState {
  double s1 = 0, s2 = 0;
};

/// Throws ConfigError(field + "/frequency_hz" | "/damping" | "/depth_db") for
/// a section the sample time ts cannot run.
inline void validate_filter(const FilterSpec& f, double ts, const std::string& field) {
  if (!std::isfinite(f.frequency_hz) || !(f.frequency_hz > 0) || !(f.frequency_hz * ts < 0.5))
    throw ConfigError(field + "/frequency_hz", "must be > 0 and below the Nyquist frequency 1/(2 ts)");
  if (!std::isfinite(f.damping) || !(f.damping > 0) || f.damping > 10)
    throw ConfigError(field + "/damping", "must be in (0, 10]");
  if (f.type == FilterType::kNotch && (!std::isfinite(f.depth_db) || !(f.depth_db > 0) || f.depth_db > 200))
    throw ConfigError(field + "/depth_db", "must be in (0, 200] dB");
  if (f.type != FilterType::kBiquad) return;
  if (!std::isfinite(f.zero_frequency_hz) || !(f.zero_frequency_hz > 0) || !(f.zero_frequency_hz * ts < 0.5))
    throw ConfigError(field + "/zero_frequency_hz", "must be > 0 and below the Nyquist frequency 1/(2 ts)");
  if (!std::isfinite(f.zero_damping) || f.zero_damping < 0 || f.zero_damping > 10)
    throw ConfigError(field + "/zero_damping", "must be in [0, 10]");
}

/// The continuous prototype (see the header comment).
inline ContinuousBiquad continuous_biquad(const FilterSpec& f) {
  const double w = 2.0 * kPi * f.frequency_hz;
  ContinuousBiquad c;
  c.d1 = 2 * f.damping * w;
  c.d0 = w * w;
  if (f.type == FilterType::kNotch) {
    c.n2 = 1;
    c.n1 = 2 * f.damping * std::pow(10.0, -f.depth_db / 20.0) * w;
    c.n0 = w * w;
  } else if (f.type == FilterType::kBiquad) {
    const double wz = 2.0 * kPi * f.zero_frequency_hz, g = (w * w) / (wz * wz);
    c.n2 = g;
    c.n1 = g * 2 * f.zero_damping * wz;
    c.n0 = w * w;
  } else {
    c.n2 = 0;
    c.n1 = 0;
    c.n0 = w * w;
  }
  return c;
}

/// Tustin with pre-warping at the section's frequency; validates first.
inline Biquad make_biquad(const FilterSpec& f, double ts, const std::string& field) {
  validate_filter(f, ts, field);
  const ContinuousBiquad c = continuous_biquad(f);
  const double w = 2.0 * kPi * f.frequency_hz;
  const double K = w / std::tan(w * ts / 2);
  const double a0 = K * K + c.d1 * K + c.d0;
  Biquad b;
  b.b0 = (c.n2 * K * K + c.n1 * K + c.n0) / a0;
  b.b1 = 2 * (c.n0 - c.n2 * K * K) / a0;
  b.b2 = (c.n2 * K * K - c.n1 * K + c.n0) / a0;
  b.a1 = 2 * (c.d0 - K * K) / a0;
  b.a2 = (K * K - c.d1 * K + c.d0) / a0;
  return b;
}

/// One step of the section (direct form II transposed). RT-safe.
inline double biquad_step(const Biquad& f, BiquadState& s, double x) noexcept {
  const double y = f.b0 * x + s.s1;
  s.s1 = f.b1 * x - f.a1 * y + s.s2;
  s.s2 = f.b2 * x - f.a2 * y;
  return y;
}

/// The state the section has after a constant input x forever (output
/// DC gain times x), so a filter switched in on a displaced rotor starts
/// without a transient. RT-safe.
/// Returns that output.
inline double biquad_prime(const Biquad& f, BiquadState& s, double x) noexcept {
  const double y = x * (f.b0 + f.b1 + f.b2) / (1 + f.a1 + f.a2);
  s.s1 = y - f.b0 * x;
  s.s2 = f.b2 * x - f.a2 * y;
  return y;
}

}  // namespace amb::control
