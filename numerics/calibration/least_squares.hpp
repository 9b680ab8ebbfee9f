// Bounded weighted least squares and what the data say about its answer.
//
// solve_least_squares minimises 0.5 |r(x)|^2 over internal coordinates x in
// [lower, upper] (box): Eigen's Levenberg-Marquardt (unsupported/
// NonLinearOptimization, MINPACK lmder) with a forward-difference Jacobian
// (step 1e-5 of the bounds' span; backward at the upper bound, so no step
// leaves the box), and the statistics get a central-difference one (step
// 1e-4: truncation ~1e-8, and an eigenvalue noise of ~1e-10 relative costs
// ~1e-6 in J, where a 1e-6 forward step would cost 1e-4); the model is
// evaluated at clamp(x), and the result is clamped. r must already be
// weighted (r_i = w_i e_i with w_i = 1 / sigma_i when the standard deviations
// are known). Fewer residuals than unknowns are padded with zeros (MINPACK
// needs m >= n; zero rows do not change the problem).
//
// analyse_fit turns the weighted Jacobian J at the solution into statistics:
//  - the SVD J = U S V^T (J's columns should be scaled alike: calibration
//    scales every coordinate so that its bounds span 1), singular values
//    relative to the largest, padded with zeros to n;
//  - undetermined directions: columns of V whose relative singular value is
//    below `threshold` (default 1e-6); a parameter is undetermined when its
//    squared components in those directions sum above 1e-6 (1e-3 of it);
//  - covariance on the determined subspace: s^2 V_r S_r^-2 V_r^T, where
//    s^2 = |r|^2 / (m - n) when there are more residuals than parameters
//    (the residual variance: the weights need only be relative) and s^2 = 1
//    when the weights were stated as 1 / sigma and m <= n; otherwise none;
//  - correlations from the covariance (determined parameters only);
//  - the 95 % quantile: Student t with m - n degrees of freedom when s^2 came
//    from the residuals, the normal 1.96 when it came from stated sigmas.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "rt/core/types.hpp"

namespace amb::calibration {

struct LeastSquaresProblem {
  std::function<Vec(const Vec& x)> residuals;  ///< weighted residuals at x (fixed length m)
  Vec x0, lower, upper;                        ///< start and box, internal coordinates
  double step = 1e-5;                          ///< forward-difference step in x (solver)
  double statistics_step = 1e-4;               ///< central-difference step in x (the statistics' Jacobian)
  int max_evaluations = 200;                   ///< residual evaluations for the solver
};

struct LeastSquaresFit {
  Vec x;             ///< clamped solution
  Vec r0, r;         ///< residuals at x0 and x
  Mat J;             ///< Jacobian at x (m x n)
  int iterations = 0, evaluations = 0;
  std::string status;
};

LeastSquaresFit solve_least_squares(const LeastSquaresProblem& problem);

/// Difference Jacobian of f at x in the box: central when `central` and both
/// x +- h stay inside, else forward (backward where x + h would leave it).
Mat jacobian(const std::function<Vec(const Vec&)>& f, const Vec& x, const Vec& fx, const Vec& lower,
             const Vec& upper, double step, bool central);

enum class VarianceSource { kResiduals, kStatedSigmas, kNone };
const char* to_string(VarianceSource v);

struct FitStatistics {
  Vec singular_values;          ///< relative to the largest, descending, n entries
  Mat directions;               ///< V (n x n), column j belongs to singular value j
  std::vector<int> undetermined_directions;  ///< columns of V below the threshold
  std::vector<bool> determined;              ///< per parameter
  Mat covariance;               ///< x space, n x n; rows/columns of undetermined parameters NaN
  Mat correlation;              ///< same layout
  double variance_factor = 1;   ///< s^2
  int dof = 0;                  ///< m - n (may be <= 0)
  VarianceSource variance = VarianceSource::kNone;
  double quantile95 = 1.959963984540054;  ///< t or z for the 95 % interval
  double threshold = 1e-6;
};

FitStatistics analyse_fit(const Mat& J, const Vec& r, bool sigmas_stated, double threshold = 1e-6);

/// The 97.5 % quantile of Student's t with `dof` degrees of freedom (dof >= 1):
/// tabulated to dof 30, then interpolated in 1/dof to the normal's 1.95996.
double student_t975(int dof);

}  // namespace amb::calibration
