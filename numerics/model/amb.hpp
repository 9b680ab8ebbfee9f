// Linearisation of a radial active magnetic bearing (paper Eq. 2).
//
// In differential driving, each axis has two opposed horseshoe electromagnets
// carrying bias current i0 plus and minus the control current i. With the
// usual assumptions (iron permeability >> air, no leakage or fringing, no
// saturation) one horseshoe of N turns, pole area A and pole half-angle alpha
// pulls with f = k i^2/g^2, k = mu0 N^2 A cos(alpha) / 4, so on the axis
//
//   f(x, i) = k [ (i0 + i)^2 / (g0 - x)^2  -  (i0 - i)^2 / (g0 + x)^2 ]
//
// and about x = 0, i = 0
//
//   f = kx x + ki i,   ki = 4 k i0 / g0^2,   kx = 4 k i0^2 / g0^3.
//
// Source: G. Schweitzer, E. Maslen (eds.), "Magnetic Bearings", Springer 2009,
// ch. 2 (magnet force of a horseshoe magnet, differential driving mode).
// kx > 0 is the open-loop (negative) stiffness: it pulls the rotor further off
// centre. The nonlinear law is used by the CVODE plant (rt/plant).
#pragma once

#include "rt/core/units.hpp"
#include "numerics/model/rotor.hpp"

namespace amb::model {

constexpr double kMu0 = 4.0e-7 * kPi;  // H/m

struct AmbLinearisation {
  double k_force_n_m2_a2 = 0.0;  ///< k of f = k i^2 / g^2 for one magnet
  double kx_n_m = 0.0;           ///< open-loop stiffness (> 0: destabilising)
  double ki_n_a = 0.0;           ///< current gain
  double bias_current_a = 0.0;
  double nominal_gap_m = 0.0;
};

/// Linearise from magnet geometry. Throws ConfigError (field relative to the
/// magnet object, e.g. "/turns") for non-positive values or alpha outside
/// [0, pi/2).
AmbLinearisation linearise(const MagnetGeometry& magnet);

/// The nonlinear differential force f(x, i) of the formula above, N.
double magnet_force(const AmbLinearisation& lin, double x_m, double i_a);

/// kx and ki of an AMB: from its explicit values when given, else from the
/// magnet. (Validation guarantees one of the two.)
AmbLinearisation amb_gains(const Amb& amb);

/// The law linearised at an operating point (x, i) instead of (0, 0):
///   kx = df/dx = 2k [(i0 + i)^2/(g0 - x)^3 + (i0 - i)^2/(g0 + x)^3],
///   ki = df/di = 2k [(i0 + i)/(g0 - x)^2 + (i0 - i)/(g0 + x)^2],
/// so at x = 0 a static current i raises kx by (1 + i^2/i0^2) and leaves ki.
/// Needs the magnet (k_force_n_m2_a2 > 0); |x| < g0.
AmbLinearisation linearise_at(const AmbLinearisation& lin, double x_m, double i_a);

/// The control current that makes the magnet law give force f at x: the root
/// nearer zero of the quadratic a (i0 + i)^2 - b (i0 - i)^2 = f/k, a = 1/(g0-x)^2,
/// b = 1/(g0+x)^2 (in a cancellation-free form; at x = 0 it is f/ki exactly).
/// NumericError when no real root exists (|f| beyond what the bias allows).
double current_for_force(const AmbLinearisation& lin, double x_m, double force_n);

}  // namespace amb::model
