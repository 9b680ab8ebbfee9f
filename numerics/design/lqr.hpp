// Linear-quadratic regulators and Kalman estimators (continuous and discrete).
//
// Why it is built this way: both are one Riccati equation plus one gain
// formula; the Riccati solver (riccati.hpp) already scales badly conditioned
// modal models and reports residuals in the original coordinates, so this
// layer only fixes the conventions, in the shape of Drake's
// linear_quadratic_regulator.h and MATLAB's lqr/lqe:
//   * regulator:  u = -K x  (negative state feedback), closed loop A - B K;
//   * estimator:  process noise w enters through G (x' = A x + B u + G w),
//     E[w w'] = Qe, measurement y = C x + v, E[v v'] = Re, E[w v'] = Ne;
//     the observer is x^' = A x^ + B u + L (y - C x^), error dynamics A - L C.
// Kalman gains are obtained by duality (the estimator Riccati equation is the
// regulator one for (A', C')), so they inherit the same scaling and checks.
#pragma once

#include "rt/core/types.hpp"

namespace amb::design {

/// State-feedback gain u = -K x.
struct LqrResult {
  Mat K;                    ///< m x n gain
  Mat X;                    ///< n x n Riccati solution (cost-to-go x' X x)
  CVec closed_loop_poles;   ///< eig(A - B K)
  double residual_rel = 0;  ///< Riccati residual, original coordinates
};

/// Continuous LQR: minimises J = int (x'Qx + u'Ru + 2 x'N u) dt.
///   K = R^-1 (B'X + N'),  X from A'X + XA - (XB+N)R^-1(XB+N)' + Q = 0.
/// A n x n, B n x m, Q n x n sym >= 0, R m x m sym > 0, N n x m (empty = 0).
/// Throws ConfigError("/A", "/B", "/Q", "/R", "/N") for malformed inputs,
/// NumericError if no stabilising solution exists.
LqrResult lqr(const Mat& A, const Mat& B, const Mat& Q, const Mat& R, const Mat& N = Mat());

/// Discrete LQR: minimises sum (x'Qx + u'Ru + 2 x'N u).
///   K = (R + B'XB)^-1 (B'XA + N'),  X from the DARE of riccati.hpp.
LqrResult dlqr(const Mat& A, const Mat& B, const Mat& Q, const Mat& R, const Mat& N = Mat());

/// Estimator gain (observer x^' = A x^ + B u + L (y - C x^)).
struct KalmanResult {
  Mat L;                    ///< n x p estimator gain
  Mat P;                    ///< n x n steady-state error covariance
  CVec estimator_poles;     ///< eig(A - L C)
  double residual_rel = 0;  ///< Riccati residual of the dual equation
  Mat M;                    ///< discrete only: filter (measurement-update) gain, n x p
};

/// Continuous Kalman-Bucy filter for x' = A x + B u + G w, y = C x + v,
/// E[w w'] = Qe (nw x nw), E[v v'] = Re (p x p, > 0), E[w v'] = Ne (nw x p, empty = 0).
///   A P + P A' - (P C' + G Ne) Re^-1 (P C' + G Ne)' + G Qe G' = 0,
///   L = (P C' + G Ne) Re^-1.
/// Throws ConfigError("/G", "/C", "/Qe", "/Re", "/Ne"), NumericError as lqr().
KalmanResult kalman(const Mat& A, const Mat& G, const Mat& C, const Mat& Qe, const Mat& Re,
                    const Mat& Ne = Mat());

/// Discrete steady-state Kalman filter for x[k+1] = A x + B u + G w, y = C x + v
/// (Ne = 0). P is the a-priori (one-step prediction) covariance:
///   P = A P A' - A P C' (C P C' + Re)^-1 C P A' + G Qe G'.
/// L = A P C' (C P C' + Re)^-1 is the PREDICTOR gain (x^[k+1|k] = A x^ + B u + L (y - C x^)),
/// M = P C' (C P C' + Re)^-1 the filter gain (x^[k|k] = x^[k|k-1] + M (y - C x^[k|k-1])).
KalmanResult dkalman(const Mat& A, const Mat& G, const Mat& C, const Mat& Qe, const Mat& Re);

}  // namespace amb::design
