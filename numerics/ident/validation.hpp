// Model validation (paper section 2.3, Figs. 6-7): adjust physical
// parameters of the model -- AMB kx and ki per bearing, the loop delay,
// optionally the amplifier bandwidth -- until the model's FRF matches the
// measured one over every compared input/output pair.
//
// Residuals. For each frequency and pair, log(G_model / G_measured) =
// ln|ratio| + j arg(ratio): the real part is the log-magnitude error (dB/8.69)
// and the imaginary part the phase error in radians, so magnitude and phase
// are weighted on one scale and a resonance's height counts no more than its
// flanks. Each residual is divided by the measurement's relative standard
// error (floored at `min_relative_error`), i.e. the fit is weighted least
// squares when the campaign reports noise, and points below `min_coherence`
// are dropped.
//
// Solver: Eigen's Levenberg-Marquardt (unsupported/NonLinearOptimization,
// MINPACK lmder port) with forward-difference Jacobians, on parameters
// scaled to O(1) (x = (p - p0) / scale). Confidence intervals: the Gauss-
// Newton covariance s^2 (J^T J)^-1 at the optimum, s^2 = SSR / (m - n), and
// +-1.96 sigma (95 % under the usual local-linearity assumption).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "numerics/ident/frf.hpp"

namespace amb::ident {

struct FitParameter {
  std::string name;
  double initial = 0.0;  ///< starting (nominal) value
  double scale = 1.0;    ///< typical change; the solver works in (p - initial) / scale
  double lower = -1e300, upper = 1e300;  ///< the model is evaluated at clamp(p)
};

/// Model FRF at the given parameter values, one outputs x inputs matrix per
/// frequency (same shape as the measurement). May throw.
using FrfModel = std::function<std::vector<CMat>(const std::vector<double>& values,
                                                 const std::vector<double>& frequencies_hz)>;

struct FitOptions {
  Pairs pairs;                      ///< compared entries (required)
  double min_coherence = 0.5;       ///< points below are not fitted
  double min_relative_error = 0.01; ///< floor of the weights (1 %)
  int max_evaluations = 400;
};

struct FitResult {
  std::vector<std::string> names;
  std::vector<double> initial, fitted, ci95;  ///< ci95: half-width of the 95 % interval
  Mat covariance;
  FrfError error_before, error_after;            ///< plain RMS over the points and pairs fitted (coherence >= min)
  FrfError weighted_before, weighted_after;      ///< weighted by the fit's weights (frf_error)
  std::vector<CMat> initial_frf, fitted_frf;
  int evaluations = 0;
  int residuals = 0;       ///< real residuals used (2 per point and pair)
  std::string solver_status;
  double cost_before = 0.0, cost_after = 0.0;  ///< weighted sum of squares
};

/// Throws ConfigError for inconsistent inputs, NumericError when the model
/// cannot be evaluated at the initial point.
FitResult fit_frf(const FrfData& measured, const std::vector<FitParameter>& parameters, const FrfModel& model,
                  const FitOptions& options);

}  // namespace amb::ident
