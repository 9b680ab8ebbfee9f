// The controller value type the loop holds, and the bumpless hand-over.
//
// A Controller is one tagged struct (no virtual functions, no heap members):
// kind says which parts are active (PID only, state-space only, or both in
// parallel), params are immutable after make_*(), state is preallocated. The
// daemon builds a Controller off the RT thread (validation may throw there),
// hands a pointer to the loop through a triple buffer, and gets the previous
// one back through a retire queue (rt/loop/controller_mailbox.hpp). The RT
// thread only calls step() and carry_over(), which never allocate or throw.
//
// "Bumpless" here means exactly this (carry_over()):
//  - The swap takes effect at a tick boundary: the new controller computes the
//    whole of the tick's command, nothing is blended.
//  - If old and new both have a PID part, the new PID starts from the old PID's
//    state per axis: integral I (in amperes, so independent of the new ki),
//    the filtered rate v (m/s) and the previous measurement y[k-1]. The
//    integral holds the static load (gravity, magnetic pull) and is NOT reset,
//    and the derivative sees no step in y[k]-y[k-1], so there is no derivative
//    kick. The carried I is clipped to the new controller's limits.
//  - The PID's measurement filters (biquad.hpp) keep their states when the new
//    PID has the same filters, and restart from steady state otherwise.
//  - The new state-space part starts from x = 0.
//  Consequently the first command of the new controller is precisely its own
//  step() from that state: u = sat(o + kp' e + I_old + ki' T e - kd' v' ) with
//  v' = a' v_old + b' (y - y_prev_old), o = C' 0 + D' y. The command changes
//  by the difference of the new and old proportional / derivative /
//  state-space terms at the current measurement, which the new controller
//  itself implies, and by nothing else (no integrator reset transient). We do
//  not re-solve the integrator to force u_new = u_old (classical output
//  matching): that would bake the old controller's P and D terms into the new
//  integrator, which then bleeds off over the integral time as a slow
//  transient of its own.
//  If only one side has a PID, the new PID (if any) starts unprimed with I = 0.
#pragma once

#include <cstdint>

#include "rt/control/parallel.hpp"

namespace amb::control {

enum class ControllerKind : std::uint8_t { kPid, kStateSpace, kParallel };

[[nodiscard]] constexpr bool has_pid(ControllerKind k) noexcept { return k != ControllerKind::kStateSpace; }
[[nodiscard]] constexpr bool has_state_space(ControllerKind k) noexcept { return k != ControllerKind::kPid; }

[[nodiscard]] constexpr const char* to_string(ControllerKind k) noexcept {
  switch (k) {
    case ControllerKind::kPid: return "pid";
    case ControllerKind::kStateSpace: return "state_space";
    case ControllerKind::kParallel: return "parallel";
  }
  return "unknown";
}

struct ControllerParams {
  std::uint32_t id = 0;  ///< caller-chosen identity, shown in telemetry
  ControllerKind kind = ControllerKind::kPid;
  double ts_s = 0.0;
  ParallelParams parts;  ///< pid used if has_pid(kind), ss if has_state_space(kind)
};

struct ControllerState {
  ParallelState parts;
};

/// Params + state in one object, the unit that travels between daemon and loop.
struct Controller {
  ControllerParams params;
  ControllerState state;

  [[nodiscard]] std::uint32_t id() const noexcept { return params.id; }
  [[nodiscard]] ControllerKind kind() const noexcept { return params.kind; }
};

/// PID-only controller; the channel limits are the PID's own limits.
inline Controller make_pid_controller(std::uint32_t id, const PidConfig& pid) {
  Controller c;
  c.params.id = id;
  c.params.kind = ControllerKind::kPid;
  c.params.ts_s = pid.ts_s;
  c.params.parts.pid = make_pid_params(pid);
  for (int i = 0; i < kAxes; ++i) {
    c.params.parts.limits.u_min_A[i] = pid.axis[static_cast<std::size_t>(i)].u_min_A;
    c.params.parts.limits.u_max_A[i] = pid.axis[static_cast<std::size_t>(i)].u_max_A;
  }
  c.state.parts = make_parallel_state(c.params.parts);
  return c;
}

/// State-space-only controller (kAxes x kAxes), clipped to `limits`.
inline Controller make_state_space_controller(std::uint32_t id, const DiscreteStateSpace& ss,
                                              const OutputLimits& limits) {
  Controller c;
  c.params.id = id;
  c.params.kind = ControllerKind::kStateSpace;
  c.params.ts_s = ss.ts_s;
  c.params.parts.ss = make_state_space_params(ss);
  if (c.params.parts.ss.n_inputs != kAxes || c.params.parts.ss.n_outputs != kAxes)
    throw ConfigError("/ss/D", "loop controllers map " + std::to_string(kAxes) + " displacements to " +
                                   std::to_string(kAxes) + " currents");
  validate_limits(limits);
  c.params.parts.limits = limits;
  c.state.parts = make_parallel_state(c.params.parts);
  return c;
}

/// PID + state-space in parallel (parallel.hpp); `limits` apply to the sum.
inline Controller make_parallel_controller(std::uint32_t id, const PidConfig& pid, const DiscreteStateSpace& ss,
                                           const OutputLimits& limits) {
  Controller c;
  c.params.id = id;
  c.params.kind = ControllerKind::kParallel;
  c.params.ts_s = pid.ts_s;
  c.params.parts = make_parallel_params(pid, ss, limits);
  c.state.parts = make_parallel_state(c.params.parts);
  return c;
}

/// One tick of any kind of controller: y (m) -> u (A).
inline StepStatus controller_step(const ControllerParams& p, ControllerState& s, const AxisVector& y_m,
                                  AxisVector& u_A) noexcept {
  switch (p.kind) {
    case ControllerKind::kPid:
      // Same arithmetic as parallel with o = 0; the channel limits equal the
      // PID's own limits (make_pid_controller), so use pid_step directly.
      return pid_step(p.parts.pid, s.parts.pid, y_m, u_A);
    case ControllerKind::kStateSpace: {
      const StepStatus st = state_space_step(p.parts.ss, s.parts.ss, y_m, s.parts.u_ss_A);
      if (is_error(st)) {
        u_A.setZero();
        return st;
      }
      const AxisVector raw = s.parts.u_ss_A;
      u_A = raw.cwiseMax(p.parts.limits.u_min_A).cwiseMin(p.parts.limits.u_max_A);
      return u_A == raw ? StepStatus::kOk : StepStatus::kSaturated;
    }
    case ControllerKind::kParallel:
      return parallel_step(p.parts, s.parts, y_m, u_A);
  }
  u_A.setZero();
  return StepStatus::kNotConfigured;
}

inline StepStatus controller_step(Controller& c, const AxisVector& y_m, AxisVector& u_A) noexcept {
  return controller_step(c.params, c.state, y_m, u_A);
}

/// Bumpless hand-over from `from` (the controller active until now) to `to`
/// (about to compute this tick's command); see the header comment for the
/// exact meaning. RT-safe: copies a few doubles, zeroes a bounded vector.
inline void carry_over(const Controller& from, Controller& to) noexcept {
  to.state.parts.ss.reset();
  to.state.parts.u_ss_A.setZero();
  if (!has_pid(to.kind())) return;
  if (!has_pid(from.kind())) {
    to.state.parts.pid = PidState{};
    return;
  }
  for (int i = 0; i < kAxes; ++i) {
    const auto k = static_cast<std::size_t>(i);
    PidAxisState s = from.state.parts.pid.axis[k];
    // Measurement filters: their states carry over only to the same filters;
    // other filters start from steady state at the next sample (no transient).
    const PidAxisParams& pf = from.params.parts.pid.axis[k];
    const PidAxisParams& pt = to.params.parts.pid.axis[k];
    bool same_filters = pf.n_filters == pt.n_filters;
    for (int j = 0; same_filters && j < pt.n_filters; ++j)
      same_filters = pf.filter[static_cast<std::size_t>(j)] == pt.filter[static_cast<std::size_t>(j)];
    if (!same_filters) s.filter_primed = false;
    s.integral_A = std::fmin(std::fmax(s.integral_A, to.params.parts.limits.u_min_A[i]),
                             to.params.parts.limits.u_max_A[i]);
    to.state.parts.pid.axis[k] = s;
  }
}

}  // namespace amb::control
