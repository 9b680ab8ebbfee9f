// Block-diagram algebra on state-space models, and frequency responses.
//
// Why it is built this way: every check of a design (closed-loop poles,
// margins, sensitivity) is an interconnection of plant and controller, and
// doing those by hand in each caller is where sign errors live. The formulas
// are the textbook ones (state vectors are stacked [x1; x2] in argument
// order); continuous and discrete systems share them, discrete ones must have
// equal sample times. feedback() refuses ill-posed loops (I - s D1 D2
// singular) instead of returning a model with an implicit algebraic loop.
//
// Frequency responses are evaluated on long grids (800-point FRF
// comparisons, sensitivity sweeps), so the state matrix is reduced ONCE to
// upper Hessenberg form H = Q' A Q (Q orthogonal); per frequency only the
// Hessenberg system (s I - H) X = Q' B is solved, an O(n^2) elimination
// instead of an O(n^3) LU. HessenbergEvaluator exposes that for callers that
// need G at arbitrary points (root refinement in checks.hpp).
#pragma once

#include <vector>

#include "rt/core/types.hpp"

namespace amb::design {

/// y = G2 (G1 u): output of sys1 feeds sys2 (sys1.ny == sys2.nu). State [x1; x2].
StateSpace series(const StateSpace& sys1, const StateSpace& sys2);
DiscreteStateSpace series(const DiscreteStateSpace& sys1, const DiscreteStateSpace& sys2);

/// y = G1 u + G2 u (same nu, ny). State [x1; x2].
StateSpace parallel(const StateSpace& sys1, const StateSpace& sys2);
DiscreteStateSpace parallel(const DiscreteStateSpace& sys1, const DiscreteStateSpace& sys2);

/// Feedback loop: y = G1 e, e = u + sign * G2 y (sign = -1: negative feedback).
/// Inputs u (sys1.nu), outputs y (sys1.ny); sys2 maps ny -> nu. State [x1; x2].
/// Throws ConfigError("/feedback", ...) if dimensions mismatch or the loop is
/// algebraically ill-posed: I - sign D2 D1 singular (reciprocal condition < 1e-12).
StateSpace feedback(const StateSpace& sys1, const StateSpace& sys2, int sign = -1);
DiscreteStateSpace feedback(const DiscreteStateSpace& sys1, const DiscreteStateSpace& sys2,
                            int sign = -1);

/// Block-diagonal: inputs [u1; u2], outputs [y1; y2], state [x1; x2].
StateSpace append(const StateSpace& sys1, const StateSpace& sys2);
DiscreteStateSpace append(const DiscreteStateSpace& sys1, const DiscreteStateSpace& sys2);

/// Static gain as a 0-state system (D = K).
StateSpace static_gain(const Mat& K);
DiscreteStateSpace static_gain(const Mat& K, double ts_s);

/// Subsystem from selected inputs to selected outputs (indices 0-based).
StateSpace select(const StateSpace& sys, const std::vector<Eigen::Index>& outputs,
                  const std::vector<Eigen::Index>& inputs);
DiscreteStateSpace select(const DiscreteStateSpace& sys, const std::vector<Eigen::Index>& outputs,
                          const std::vector<Eigen::Index>& inputs);

/// G(s) = C (sI - A)^-1 B + D evaluated at arbitrary complex points, after one
/// Hessenberg reduction of A (O(n^3) once, O(n^2 (1 + nu)) per point).
class HessenbergEvaluator {
 public:
  HessenbergEvaluator(const Mat& A, const Mat& B, const Mat& C, const Mat& D);
  /// G at the complex point s (continuous: s = j w; discrete: z = e^{j w T}).
  /// Throws NumericError if s is (numerically) a pole.
  [[nodiscard]] CMat at(cdouble s) const;
  [[nodiscard]] Eigen::Index n_outputs() const { return C_.rows(); }
  [[nodiscard]] Eigen::Index n_inputs() const { return B_.cols(); }

 private:
  /// Hessenberg form of A, row-major so the row operations of the
  /// elimination run over contiguous memory.
  Eigen::Matrix<cdouble, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> H_;
  CMat B_;  ///< Q' B
  CMat C_;  ///< C Q
  Mat D_;
};

/// Frequency response on a grid of angular frequencies omega_rad_s [rad/s].
/// Continuous: G(j w). Discrete: G(e^{j w T}) with T = ts_s (w up to pi/T is
/// meaningful; higher w aliases). Each element is ny x nu.
/// Throws NumericError if a grid point hits a pole.
std::vector<CMat> frequency_response(const StateSpace& sys, const Vec& omega_rad_s);
std::vector<CMat> frequency_response(const DiscreteStateSpace& sys, const Vec& omega_rad_s);

/// Log-spaced grid of n points from w_lo to w_hi [rad/s] (n >= 2, 0 < w_lo < w_hi).
Vec logspace_grid(double w_lo, double w_hi, Eigen::Index n);

}  // namespace amb::design
