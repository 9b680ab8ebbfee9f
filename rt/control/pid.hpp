// Discrete PID for the four bearing axes (2 bearings x 2 planes).
//
// The paper stabilises the AMB rotor with a decentralised PID first and adds the
// LQG controller in parallel later; this is that PID, one independent loop per
// axis, in the step(params, state, in, out) shape of DESIGN.md §1. Params are
// immutable and precomputed at configure time; State is a small fixed-size
// struct, so step() cannot allocate.
//
// Per axis, with e[k] = r - y[k] (r = setpoint_m, y = measured displacement, m),
// sample time T (s), output u in A:
//
//   filters        optional second-order sections (notch, low-pass; see
//                  biquad.hpp) on the measurement, in list order; y below is
//                  the filtered measurement. They are primed to their steady
//                  state on the first sample, so switching one in makes no
//                  transient.
//   proportional   p[k] = kp e[k]
//   derivative     derivative on the measurement (no kick when r changes),
//                  filtered by a first-order low pass tau = 1 / (2 pi f_c),
//                  discretised with backward Euler (stable for any f_c):
//                    v[k] = a v[k-1] + b (y[k] - y[k-1]),
//                    a = tau / (tau + T),  b = 1 / (tau + T)        [v in m/s]
//                    d[k] = -kd v[k]
//                  (v approximates dy/dt; -kd dy/dt = kd de/dt for constant r).
//                  At the first sample y[k-1] := y[k], so there is no start kick.
//   integral       backward Euler, stored in output units (A) so that a change
//                  of ki in a controller swap does not rescale it:
//                    I[k] = I[k-1] + ki T e[k]
//   output         u[k] = sat(o + p[k] + I[k] + d[k], u_min, u_max)
//                  (o is an additive offset, used by the parallel controller to
//                  saturate the *sum* PID + state-space, see parallel.hpp).
//
// Anti-windup: conditional integration (clamping). The integrator update is
// skipped in a tick when the candidate output o + p + I[k-1] + ki T e + d is
// beyond a limit AND the integrator increment pushes further into that limit;
// integration continues when it would pull the output back. In addition I is
// kept inside [u_min, u_max] (an integrator alone never asks for more than the
// amplifier can give; this also bounds a carried-over integrator after a swap).
// Conditional integration was chosen over back-calculation because it needs no
// extra tracking time constant and its effect is easy to state and test: while
// saturated in the direction of e, I stays exactly constant.
//
// Failure modes: a non-finite y on any axis gives StepStatus::kNonFinite, u = 0
// on all axes and an untouched state (the loop trips to its safe controller).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <string>

#include "rt/control/biquad.hpp"
#include "rt/control/step_status.hpp"
#include "rt/core/error.hpp"
#include "rt/core/types.hpp"

namespace amb::control {

/// Number of bearing axes: bearing A x, bearing A y, bearing B x, bearing B y.
inline constexpr int kAxes = 4;
using AxisVector = Eigen::Matrix<double, kAxes, 1>;

/// User-facing gains of one axis (SI units).
struct PidAxisConfig {
  double kp_A_per_m = 0.0;         ///< proportional gain
  double ki_A_per_m_s = 0.0;       ///< integral gain
  double kd_A_s_per_m = 0.0;       ///< derivative gain
  double derivative_cutoff_hz = 1000.0;  ///< low pass of the derivative, > 0
  double setpoint_m = 0.0;         ///< reference position r
  double u_min_A = -1.0;           ///< output limits, u_min < u_max
  double u_max_A = 1.0;
  bool tustin_derivative = false;  ///< derivative filter by Tustin (else backward Euler)
  std::array<FilterSpec, kMaxFilters> filters{};  ///< measurement filters, the first n_filters used
  int n_filters = 0;
};

struct PidConfig {
  double ts_s = 1e-4;  ///< sample time T
  std::array<PidAxisConfig, kAxes> axis{};
};

/// Immutable parameters of one axis, precomputed from PidAxisConfig.
struct PidAxisParams {
  double kp = 0.0, ki_ts = 0.0, kd = 0.0;  ///< kp, ki*T, kd
  double rate_a = 0.0, rate_b = 0.0;       ///< derivative filter a, b (see header)
  double setpoint_m = 0.0;
  double u_min_A = 0.0, u_max_A = 0.0;
  std::array<Biquad, kMaxFilters> filter{};  ///< measurement filters, the first n_filters run
  int n_filters = 0;
};

struct PidParams {
  double ts_s = 0.0;
  std::array<PidAxisParams, kAxes> axis{};
};

/// Per-axis state, all in physical units so it can be carried between
/// controllers with different gains (see controller.hpp, bumpless swap).
struct PidAxisState {
  double integral_A = 0.0;     ///< I[k-1]
  double rate_m_s = 0.0;       ///< filtered dy/dt, v[k-1]
  double y_prev_m = 0.0;       ///< y[k-1]
  bool primed = false;         ///< false until the first sample has been seen
  std::array<BiquadState, kMaxFilters> filter{};  ///< measurement filter sections
  bool filter_primed = false;  ///< false until the filters have been set to steady state
};

struct PidState {
  std::array<PidAxisState, kAxes> axis{};
};

/// Validates `cfg` and precomputes the discrete coefficients.
/// Throws ConfigError (field path "/axis/<i>/<name>") for T <= 0, a
/// non-finite or negative gain, f_c <= 0 or u_min >= u_max.
inline PidParams make_pid_params(const PidConfig& cfg) {
  if (!(cfg.ts_s > 0.0) || !std::isfinite(cfg.ts_s)) throw ConfigError("/ts_s", "sample time must be > 0");
  PidParams p;
  p.ts_s = cfg.ts_s;
  for (int i = 0; i < kAxes; ++i) {
    const PidAxisConfig& c = cfg.axis[static_cast<std::size_t>(i)];
    const std::string at = "/axis/" + std::to_string(i) + "/";
    auto check_gain = [&](double v, const char* name) {
      if (!std::isfinite(v) || v < 0.0) throw ConfigError(at + name, "gain must be finite and >= 0");
    };
    check_gain(c.kp_A_per_m, "kp_A_per_m");
    check_gain(c.ki_A_per_m_s, "ki_A_per_m_s");
    check_gain(c.kd_A_s_per_m, "kd_A_s_per_m");
    if (!(c.derivative_cutoff_hz > 0.0) || !std::isfinite(c.derivative_cutoff_hz))
      throw ConfigError(at + "derivative_cutoff_hz", "must be finite and > 0");
    if (!std::isfinite(c.setpoint_m)) throw ConfigError(at + "setpoint_m", "must be finite");
    if (!std::isfinite(c.u_min_A) || !std::isfinite(c.u_max_A) || !(c.u_min_A < c.u_max_A))
      throw ConfigError(at + "u_max_A", "need finite u_min_A < u_max_A");
    const double tau = 1.0 / (2.0 * kPi * c.derivative_cutoff_hz);
    PidAxisParams& a = p.axis[static_cast<std::size_t>(i)];
    a.kp = c.kp_A_per_m;
    a.ki_ts = c.ki_A_per_m_s * cfg.ts_s;
    a.kd = c.kd_A_s_per_m;
    if (c.tustin_derivative) {
      // s/(1 + s tau) by Tustin: the same recursion with other coefficients
      // (numerics/design/pid.hpp documents both; design and RT must agree).
      if (!(cfg.ts_s < 2.0 * tau)) throw ConfigError(at + "derivative_cutoff_hz", "Tustin needs the cutoff below 1/(pi T)");
      a.rate_a = (2.0 * tau - cfg.ts_s) / (2.0 * tau + cfg.ts_s);
      a.rate_b = 2.0 / (2.0 * tau + cfg.ts_s);
    } else {
      a.rate_a = tau / (tau + cfg.ts_s);
      a.rate_b = 1.0 / (tau + cfg.ts_s);
    }
    a.setpoint_m = c.setpoint_m;
    a.u_min_A = c.u_min_A;
    a.u_max_A = c.u_max_A;
    if (c.n_filters < 0 || c.n_filters > kMaxFilters)
      throw ConfigError(at + "filters", "at most " + std::to_string(kMaxFilters) + " filter sections");
    a.n_filters = c.n_filters;
    for (int j = 0; j < c.n_filters; ++j)
      a.filter[static_cast<std::size_t>(j)] =
          make_biquad(c.filters[static_cast<std::size_t>(j)], cfg.ts_s, at + "filters/" + std::to_string(j));
  }
  return p;
}

/// One axis, with explicit offset and limits (the building block of
/// pid_step and of the parallel controller). Returns true when the axis is at
/// its limit: u was clipped, or anti-windup held the integrator this tick.
/// Precondition: y finite (checked by the callers).
inline bool pid_axis_step(const PidAxisParams& p, PidAxisState& s, double y_m, double offset_A, double u_min_A,
                          double u_max_A, double& u_A) noexcept {
  if (!s.filter_primed) {
    double x = y_m;
    for (int j = 0; j < p.n_filters; ++j)
      x = biquad_prime(p.filter[static_cast<std::size_t>(j)], s.filter[static_cast<std::size_t>(j)], x);
    s.filter_primed = true;
  }
  for (int j = 0; j < p.n_filters; ++j)
    y_m = biquad_step(p.filter[static_cast<std::size_t>(j)], s.filter[static_cast<std::size_t>(j)], y_m);
  if (!s.primed) {
    s.y_prev_m = y_m;
    s.rate_m_s = 0.0;
    s.primed = true;
  }
  const double e = p.setpoint_m - y_m;
  s.rate_m_s = p.rate_a * s.rate_m_s + p.rate_b * (y_m - s.y_prev_m);
  s.y_prev_m = y_m;
  const double prop = p.kp * e;
  const double deriv = -p.kd * s.rate_m_s;
  const double increment = p.ki_ts * e;
  const double candidate = offset_A + prop + s.integral_A + increment + deriv;
  const bool winds_up = (candidate > u_max_A && increment > 0.0) || (candidate < u_min_A && increment < 0.0);
  if (!winds_up) s.integral_A += increment;
  s.integral_A = std::fmin(std::fmax(s.integral_A, u_min_A), u_max_A);
  const double raw = offset_A + prop + s.integral_A + deriv;
  u_A = std::fmin(std::fmax(raw, u_min_A), u_max_A);
  return u_A != raw || winds_up;
}

/// Four-axis PID step: u = sat(PID(y)) with each axis' own limits.
/// Returns kOk, kSaturated (any axis at its limit, see pid_axis_step) or
/// kNonFinite (u = 0, state kept).
inline StepStatus pid_step(const PidParams& params, PidState& state, const AxisVector& y_m,
                           AxisVector& u_A) noexcept {
  if (!y_m.allFinite()) {
    u_A.setZero();
    return StepStatus::kNonFinite;
  }
  bool saturated = false;
  for (int i = 0; i < kAxes; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const PidAxisParams& p = params.axis[k];
    double u = 0.0;
    saturated |= pid_axis_step(p, state.axis[k], y_m[i], 0.0, p.u_min_A, p.u_max_A, u);
    u_A[i] = u;
  }
  return saturated ? StepStatus::kSaturated : StepStatus::kOk;
}

}  // namespace amb::control
