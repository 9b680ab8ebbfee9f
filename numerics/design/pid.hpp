// Discrete PID design data per axis and its linear state-space realization.
//
// Why it is built this way: the PID that levitates the rotor is run by the
// RT-safe code in rt/control; the design side needs the SAME controller as
// an LTI model to build the PID-stabilised plant the LQG is designed on and
// to check loops (margins, sensitivity). So this header fixes the
// discretisation exactly and documents it, and rt/control must implement the
// same difference equations:
//   e[k]  = r[k] - y[k]                               (error; r = 0 in the loop)
//   I[k]  = I[k-1] + T e[k]                           (backward Euler integrator)
//   d[k]  = alpha d[k-1] + beta (e[k] - e[k-1])       (filtered derivative)
//   u[k]  = kp e[k] + ki I[k] + kd d[k]               (then clipped to +-output_limit)
// The derivative is kd s / (1 + s / wf), wf = 2 pi derivative_cutoff_hz,
// discretised by
//   backward Euler: s -> (z-1)/(T z):  alpha = 1/(1 + T wf),          beta = wf/(1 + T wf)
//   Tustin:         s -> (2/T)(z-1)/(z+1):
//                   alpha = (2 - T wf)/(2 + T wf),  beta = 2 wf/(2 + T wf)
// The realization maps e -> u (input e, output u). Used as a feedback
// controller on the measurement y with r = 0 it maps y -> v = PID(y) and the
// actuator command is u = -v: the same negative-feedback convention as every
// controller in amb::design (see checks.hpp). The output limit and any
// anti-windup are nonlinear and NOT part of the LTI realization; it is only
// valid while the output stays inside +-output_limit.
// Measurement filters (notch, second-order low-pass; rt/control/biquad.hpp)
// act on e before the PID, in list order, each a direct-form-II-transposed
// section with the RT filter's coefficients: u = PID(F_n(...F_1(e))). With r
// = 0 filtering e = -y equals the RT PID's filtering of y (linear, DC gain 1).
// States (in this order, omitted when absent): the filter sections' (s1, s2),
// integrator state I[k-1], derivative state xd[k] = alpha d[k-1] - beta e[k-1].
#pragma once

#include <string>
#include <vector>

#include "rt/control/biquad.hpp"
#include "rt/core/types.hpp"

namespace amb::design {

enum class DerivativeDiscretization { kBackwardEuler, kTustin };

/// PID design data for one axis. Units: e in the sensor unit (m), u in the
/// actuator unit (A): kp [A/m], ki [A/(m s)], kd [A s/m].
struct PidAxis {
  double kp = 0;
  double ki = 0;
  double kd = 0;
  double derivative_cutoff_hz = 1000;  ///< first-order low-pass on the derivative
  double output_limit = 1;             ///< |u| <= output_limit (not in the LTI model)
  double ts_s = 1e-4;                  ///< sample time [s]
  DerivativeDiscretization derivative = DerivativeDiscretization::kTustin;
  std::vector<control::FilterSpec> filters;  ///< on e before the PID, at most control::kMaxFilters
};

/// Throws ConfigError(prefix + "/kp" | "/ki" | "/kd" | "/derivative_cutoff_hz" |
/// "/output_limit" | "/ts_s") for non-finite values, ts_s <= 0, cutoff <= 0,
/// output_limit <= 0, or (Tustin) cutoff >= Nyquist; and
/// prefix + "/filters[/<j>/<field>]" for a filter the RT PID could not run.
void validate(const PidAxis& pid, const std::string& field_prefix = "");

/// SISO realization e -> u of one axis (see header comment for the states).
DiscreteStateSpace pid_realization(const PidAxis& pid);

/// The filter sections alone, e -> e_f (identity without filters).
DiscreteStateSpace filter_realization(const PidAxis& pid);

/// Diagonal MIMO realization: axis i maps e_i -> u_i. All axes must share ts_s
/// (ConfigError("/<i>/ts_s") otherwise); fields are prefixed "/<i>".
DiscreteStateSpace pid_realization(const std::vector<PidAxis>& axes);

}  // namespace amb::design
