// Continuous-to-discrete conversion: exact ZOH, Tustin (optionally
// prewarped), and exact ZOH with an input delay that is not a multiple of
// the sample time.
//
// Why it is built this way: the rig samples at 10 kHz and the controller's
// output is applied one (possibly fractional) sample after the measurement.
// That delay is part of the plant the controller is designed and checked
// against, so it is discretised EXACTLY, not approximated by a Pade term:
// with tau = d T + f (d integer, 0 <= f < T) the input seen by the plant over
// one sample switches from u[k-d-1] to u[k-d] at t = kT + f, giving
//   x[k+1] = Phi x[k] + Gamma0 u[k-d] + Gamma1 u[k-d-1],
//   Phi    = e^{AT},
//   Gamma0 = int_0^{T-f} e^{As} ds B,
//   Gamma1 = e^{A(T-f)} int_0^{f} e^{As} ds B,
// which is the state-space form of the modified z-transform. Delayed inputs
// become extra states (a shift register of u). All exponentials come from the
// augmented matrix exp([A B; 0 0] h) = [e^{Ah}, int_0^h e^{As} ds B; 0, I]
// (Eigen's unsupported MatrixFunctions, scaling and squaring with Pade), which
// is exact for singular A (integrators, rigid-body modes) where formulas with
// A^-1 are not.
//
// Tustin maps s = c (z-1)/(z+1) with c = 2/T, or c = w_p / tan(w_p T/2) when a
// prewarp frequency w_p is given, so the discrete and continuous frequency
// responses agree exactly at w_p (used for controllers whose notch/peak
// frequencies matter). The realization is the balanced one
//   Ad = (I - A/c)^-1 (I + A/c),  Bd = sqrt(2/c) (I - A/c)^-1 B,
//   Cd = sqrt(2/c) C (I - A/c)^-1, Dd = D + C (I - A/c)^-1 B / c.
#pragma once

#include "rt/core/types.hpp"

namespace amb::design {

/// Exact zero-order-hold discretisation, sample time ts_s > 0 [s].
/// Ad = e^{A T}, Bd = int_0^T e^{As} ds B, Cd = C, Dd = D.
/// Throws ConfigError("/ts_s") if ts_s <= 0 or not finite, ConfigError("/A"...)
/// for inconsistent dimensions.
DiscreteStateSpace c2d_zoh(const StateSpace& sys, double ts_s);

/// Tustin (bilinear) discretisation, optional prewarp frequency [rad/s]
/// (0 = none). Requires 0 <= prewarp_rad_s < pi / ts_s, and (I - A/c)
/// invertible (no continuous pole at s = c). Throws ConfigError("/ts_s",
/// "/prewarp_rad_s"), NumericError if I - A/c is singular.
DiscreteStateSpace c2d_tustin(const StateSpace& sys, double ts_s, double prewarp_rad_s = 0.0);

/// Exact ZOH discretisation of sys with an input delay delay_s >= 0 [s]
/// (tau = d T + f). The discrete state is [x; u[k-1]; ...; u[k-nd]] with
/// nd = d + (f > 0 ? 1 : 0) extra blocks of nu states; inputs and outputs are
/// those of sys. Output: y[k] = C x[k] + D u(kT), with u(kT) = u[k-d] if
/// f == 0, else u[k-d-1]. delay_s = 0 gives c2d_zoh. Fractions f below
/// 1e-12 T are treated as 0 (a delay of exactly d samples).
/// Throws ConfigError("/ts_s", "/delay_s").
DiscreteStateSpace c2d_zoh_delay(const StateSpace& sys, double ts_s, double delay_s);

}  // namespace amb::design
