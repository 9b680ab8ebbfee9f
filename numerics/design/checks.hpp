// Loop checks of a discrete plant/controller pair: closed-loop stability,
// loop-at-a-time margins, and ISO 14839-3 sensitivity zones.
//
// Why it is built this way: a controller is only swapped into the running
// rig after these checks pass, so they must be unambiguous about signs.
// CONVENTION (the same for every controller of amb::design: PID realizations,
// LQG controllers): the controller maps the measurement y (ny) to v (nu) and
// the actuator command is u = -v, i.e. u = -K(z) y, negative feedback. The
// plant maps u -> y. A parallel LQG is the parallel() sum of the PID and LQG
// controllers in this convention.
//
// Stability is decided on the closed-loop state matrix (poles, max modulus,
// stable iff < 1), not on frequency data. Margins and sensitivity use
// frequency responses of plant and controller computed separately (one
// Hessenberg reduction each), combined per frequency with small ny x nu
// complex algebra, which keeps 800-point sweeps cheap. Crossovers found on
// the grid are refined by root finding on the exact frequency response, and
// local maxima of |S_ii| by golden-section search, so results do not depend
// on the grid spacing to more than the refinement tolerance (relative in
// frequency: 1e-10 for crossovers (Illinois regula falsi), 1e-7 for peaks
// (golden section; the peak value is flat to second order, so its relative
// error is ~1e-14). A peak narrower than the grid spacing can be missed; raise
// n_grid for very lightly damped closed loops.
//
// Margins break ONE loop at a time (at the plant input u_i or output y_i)
// with all other loops closed: l_i = e_i' (I + L E_i)^-1 L e_i, L = K P (input)
// or P K (output), E_i = I - e_i e_i'; gain margin = 1/|l_i| at phase
// crossovers (l_i real negative), phase margin = 180 deg + arg l_i at gain
// crossovers (|l_i| = 1).
//
// Sensitivity (ISO 14839-3): disturbance injected at sensor output i, all
// loops closed: S = (I + P K)^-1, peak of |S_ii| over frequency as a
// magnitude ratio (not dB). Zones: A < 3, B < 4, C < 5, D otherwise.
#pragma once

#include <limits>
#include <vector>

#include "rt/core/types.hpp"

namespace amb::design {

/// Closed-loop poles of plant with u = -K(z) y.
struct StabilityReport {
  CVec poles;           ///< all closed-loop poles (z-plane)
  double max_modulus = 0;
  bool stable = false;  ///< max_modulus < 1
  CVec unstable_poles;  ///< poles with |z| >= 1
};

enum class LoopBreak { kPlantInput, kPlantOutput };

struct CheckOptions {
  Eigen::Index n_grid = 1000;  ///< log-spaced grid points up to Nyquist
  double w_min_rad_s = 0;      ///< lowest grid frequency; 0 -> 1e-5 * pi / ts
  LoopBreak loop_break = LoopBreak::kPlantInput;
};

/// Margins of one loop (others closed). Frequencies in rad/s.
struct LoopMargin {
  Eigen::Index loop = 0;
  double gain_margin = std::numeric_limits<double>::infinity();  ///< smallest factor > 1 (inf: none)
  double gain_margin_freq_rad_s = std::numeric_limits<double>::quiet_NaN();
  double gain_margin_lower = 0;  ///< largest factor < 1 that destabilises (0: none)
  double gain_margin_lower_freq_rad_s = std::numeric_limits<double>::quiet_NaN();
  double phase_margin_deg = std::numeric_limits<double>::infinity();  ///< min |PM| (signed; inf: no crossover)
  double phase_margin_freq_rad_s = std::numeric_limits<double>::quiet_NaN();
  double delay_margin_s = std::numeric_limits<double>::infinity();  ///< PM / w_c (when PM > 0)
};

/// Sensitivity peak of one channel.
struct SensitivityPeak {
  Eigen::Index channel = 0;
  double peak = 0;          ///< max |S_ii| (magnitude ratio)
  double freq_rad_s = 0;
  char zone = 'D';          ///< ISO 14839-3 zone A/B/C/D
};

struct LoopCheck {
  StabilityReport stability;
  std::vector<LoopMargin> margins;
  std::vector<SensitivityPeak> sensitivity;
};

/// ISO 14839-3 zone of a sensitivity peak (magnitude ratio): A < 3, B < 4, C < 5, else D.
char iso14839_zone(double peak);

/// Closed-loop poles of plant (ny x nu) with controller (nu x ny), u = -K y.
/// Throws ConfigError("/controller") on dimension or sample-time mismatch,
/// ("/feedback") for an ill-posed algebraic loop.
StabilityReport closed_loop_stability(const DiscreteStateSpace& plant,
                                      const DiscreteStateSpace& controller);

/// Loop-at-a-time margins, one entry per loop (nu for PlantInput, ny for PlantOutput).
/// Throws as closed_loop_stability(), NumericError if a grid point hits a pole
/// on the unit circle.
std::vector<LoopMargin> loop_margins(const DiscreteStateSpace& plant,
                                     const DiscreteStateSpace& controller,
                                     const CheckOptions& opts = {});

/// Sensitivity peaks per sensor channel (ny entries).
std::vector<SensitivityPeak> sensitivity_peaks(const DiscreteStateSpace& plant,
                                               const DiscreteStateSpace& controller,
                                               const CheckOptions& opts = {});

/// All of the above.
LoopCheck check_loop(const DiscreteStateSpace& plant, const DiscreteStateSpace& controller,
                     const CheckOptions& opts = {});

}  // namespace amb::design
