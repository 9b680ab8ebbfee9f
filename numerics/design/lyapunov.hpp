// Lyapunov equations and Gramians.
//
// Why it is built this way: SLICOT's Bartels-Stewart (SB03MD) and Hammarling
// (SB03OD, which returns the Cholesky factor directly) solvers do the work.
// As for Riccati equations, badly scaled modal models are first rescaled by a
// diagonal similarity from TB01ID; Gramians transform congruently under it
// (Wc = D Wcs D, Wo = D^-1 Wos D^-1), so nothing is lost by scaling, and the
// residuals are evaluated in the original coordinates. Gramians are returned
// with their Cholesky-type factors (Wc = Lc Lc', Wo = Lo Lo'), because the
// square-root balancing method needs the factors and squaring them up and
// re-factoring would lose half the digits of the small Hankel singular
// values.
#pragma once

#include "rt/core/types.hpp"

namespace amb::design {

/// Solution of a Lyapunov equation with its relative residual.
struct LyapunovResult {
  Mat X;                    ///< n x n symmetric
  double residual_rel = 0;  ///< see lyap() / dlyap()
};

/// Continuous Lyapunov equation  A X + X A' + Q = 0  (A n x n, Q symmetric).
/// residual_rel = ||AX + XA' + Q||_F / (2 ||AX||_F + ||Q||_F).
/// A need not be stable, only lambda_i + lambda_j != 0 for all i, j.
/// Throws ConfigError("/A", "/Q") on bad dimensions, NumericError when the
/// equation is (nearly) singular or the Schur factorisation fails.
LyapunovResult lyap(const Mat& A, const Mat& Q);

/// Discrete Lyapunov (Stein) equation  A X A' - X + Q = 0.
/// residual_rel = ||AXA' - X + Q||_F / (||AXA'||_F + ||X||_F + ||Q||_F).
/// Requires lambda_i lambda_j != 1. Failure modes as lyap().
LyapunovResult dlyap(const Mat& A, const Mat& Q);

/// Controllability and observability Gramians of a stable system.
///   continuous:  A Wc + Wc A' + B B' = 0,   A' Wo + Wo A + C' C = 0
///   discrete:    A Wc A' - Wc + B B' = 0,   A' Wo A - Wo + C' C = 0
/// Factors: Wc = Lc Lc', Wo = Lo Lo' (Lc, Lo n x n, from SB03OD in scaled
/// coordinates). Residuals relative as in lyap()/dlyap().
struct GramianResult {
  Mat Wc, Wo;
  Mat Lc, Lo;
  double residual_c = 0, residual_o = 0;
};

/// Throws ConfigError("/A") if A is not square / B, C inconsistent;
/// NumericError if A is not stable (continuous) / convergent (discrete).
GramianResult gramians(const StateSpace& sys);
GramianResult gramians(const DiscreteStateSpace& sys);

}  // namespace amb::design
