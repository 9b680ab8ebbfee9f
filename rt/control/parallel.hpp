// Parallel controller: u = sat(u_PID + u_SS), per channel.
//
// The paper's scheme (Fig. 8): the PID keeps the rigid modes stable and an
// additional LQG controller, designed on the PID-stabilised plant, acts in
// parallel on the same measurements to damp the flexible modes. Both see the
// same y (4 bearing displacements) and their currents add.
//
// Saturation is applied once, to the sum, per channel (u_min_A/u_max_A of
// OutputLimits; in a parallel controller these replace the PID's own limits).
// The PID's conditional-integration anti-windup looks at the saturated *sum*:
// the state-space output enters pid_axis_step as the offset o, so the
// integrator freezes when the total command sits at a limit, whichever part
// pushed it there.
#pragma once

#include "rt/control/pid.hpp"
#include "rt/control/state_space_controller.hpp"

namespace amb::control {

/// Per-channel command limits (A).
struct OutputLimits {
  AxisVector u_min_A = AxisVector::Constant(-1.0);
  AxisVector u_max_A = AxisVector::Constant(1.0);
};

struct ParallelParams {
  PidParams pid;
  StateSpaceParams ss;  ///< n_inputs == n_outputs == kAxes
  OutputLimits limits;
};

struct ParallelState {
  PidState pid;
  StateSpaceState ss;
  AxisVector u_ss_A = AxisVector::Zero();  ///< last state-space contribution (telemetry, tests)
};

/// Checks the limits (finite, u_min < u_max per channel); throws ConfigError.
inline void validate_limits(const OutputLimits& l) {
  for (int i = 0; i < kAxes; ++i)
    if (!std::isfinite(l.u_min_A[i]) || !std::isfinite(l.u_max_A[i]) || !(l.u_min_A[i] < l.u_max_A[i]))
      throw ConfigError("/limits/" + std::to_string(i), "need finite u_min_A < u_max_A");
}

/// Builds parallel parameters; the state-space part must map kAxes
/// measurements to kAxes currents at the PID's sample time.
inline ParallelParams make_parallel_params(const PidConfig& pid, const DiscreteStateSpace& ss,
                                           const OutputLimits& limits) {
  ParallelParams p;
  p.pid = make_pid_params(pid);
  p.ss = make_state_space_params(ss, pid.ts_s);
  if (p.ss.n_inputs != kAxes || p.ss.n_outputs != kAxes)
    throw ConfigError("/ss/D", "parallel state-space part must be " + std::to_string(kAxes) + "x" +
                                   std::to_string(kAxes));
  validate_limits(limits);
  p.limits = limits;
  return p;
}

inline ParallelState make_parallel_state(const ParallelParams& p) {
  ParallelState s;
  s.ss = make_state_space_state(p.ss);
  return s;
}

/// u = sat(PID(y; offset = u_SS) + u_SS). Returns kOk, kSaturated, kNonFinite
/// (u = 0, states untouched) or kDimensionMismatch.
inline StepStatus parallel_step(const ParallelParams& p, ParallelState& s, const AxisVector& y_m,
                                AxisVector& u_A) noexcept {
  if (!y_m.allFinite()) {
    u_A.setZero();
    return StepStatus::kNonFinite;
  }
  const StepStatus ss_status = state_space_step(p.ss, s.ss, y_m, s.u_ss_A);
  if (is_error(ss_status)) {
    u_A.setZero();
    return ss_status;
  }
  bool saturated = false;
  for (int i = 0; i < kAxes; ++i) {
    const auto k = static_cast<std::size_t>(i);
    double u = 0.0;
    saturated |= pid_axis_step(p.pid.axis[k], s.pid.axis[k], y_m[i], s.u_ss_A[i], p.limits.u_min_A[i],
                               p.limits.u_max_A[i], u);
    u_A[i] = u;
  }
  return saturated ? StepStatus::kSaturated : StepStatus::kOk;
}

}  // namespace amb::control
