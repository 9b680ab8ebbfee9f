// Algebraic Riccati equations (continuous and discrete), scaled and checked.
//
// Why it is built this way: the solver itself is SLICOT's SB02OD (deflating
// subspaces of the extended pencil, the algorithm behind MATLAB's care/dare).
// What this layer adds is what SB02OD cannot know about our plants: flexible
// rotor models in modal coordinates are badly scaled (w^2 up to 1e8 next to
// 1, input gains and mode shapes of very different size). Before solving, the
// state is rescaled by a diagonal similarity x = D xs, with D from SLICOT's
// TB01ID balancing of the system matrix [A B; Q^1/2 0]; the equation is solved
// for the scaled data and X is mapped back (X = D^-1 Xs D^-1). The residual
// is always evaluated in the ORIGINAL coordinates, relative to the size of
// the terms, so a small number means the caller's equation is solved, not the
// scaled one. If the residual is not small one Newton (Kleinman / Hewer)
// correction step is applied, which is the standard cure for the loss of
// digits in the final linear solve of the Schur method.
#pragma once

#include <string>

#include "rt/core/types.hpp"

namespace amb::design {

/// Stabilising solution of an algebraic Riccati equation.
struct RiccatiResult {
  Mat X;                    ///< n x n symmetric, stabilising
  double residual_rel = 0;  ///< relative residual in the original coordinates (see care/dare)
  CVec closed_loop_poles;   ///< eig of the optimal closed loop (A - B K)
  std::string route;        ///< "SB02MD" (Schur, continuous, no N, R well conditioned) or "SB02OD"
};

/// Continuous-time algebraic Riccati equation
///     A'X + XA - (XB + N) R^-1 (XB + N)' + Q = 0,
/// A n x n, B n x m, Q n x n symmetric >= 0 (in the sense required by
/// stabilisability/detectability), R m x m symmetric > 0, N n x m cross term
/// (empty = 0). Units: whatever the model uses; X has units of Q * time.
/// residual_rel = ||res||_F / (||A'X||_F + ||XA||_F + ||(XB+N)R^-1(XB+N)'||_F + ||Q||_F).
/// Throws ConfigError("/A" | "/B" | "/Q" | "/R" | "/N") on dimension errors or
/// non-finite entries, NumericError when SB02OD fails (no stabilising
/// solution: (A,B) not stabilisable, eigenvalues of the Hamiltonian on the
/// imaginary axis, ...).
RiccatiResult care(const Mat& A, const Mat& B, const Mat& Q, const Mat& R, const Mat& N = Mat());

/// Discrete-time algebraic Riccati equation
///     A'XA - X - (A'XB + N)(R + B'XB)^-1 (A'XB + N)' + Q = 0,
/// same dimensions and failure modes as care().
/// residual_rel = ||res||_F / (||A'XA||_F + ||X||_F + ||(A'XB+N)(R+B'XB)^-1(..)'||_F + ||Q||_F).
RiccatiResult dare(const Mat& A, const Mat& B, const Mat& Q, const Mat& R, const Mat& N = Mat());

/// Relative residual of care() for a given X (original coordinates).
double care_residual(const Mat& A, const Mat& B, const Mat& Q, const Mat& R, const Mat& N,
                     const Mat& X);
/// Relative residual of dare() for a given X (original coordinates).
double dare_residual(const Mat& A, const Mat& B, const Mat& Q, const Mat& R, const Mat& N,
                     const Mat& X);

}  // namespace amb::design
