// LQR and Kalman gains on top of riccati.hpp; see lqr.hpp.
#include "numerics/design/lqr.hpp"

#include "numerics/design/detail.hpp"
#include "numerics/design/riccati.hpp"

namespace amb::design {

LqrResult lqr(const Mat& A, const Mat& B, const Mat& Q, const Mat& R, const Mat& N) {
  const auto ric = care(A, B, Q, R, N);
  const Mat Nn = N.size() ? N : Mat::Zero(B.rows(), B.cols());
  LqrResult out;
  out.X = ric.X;
  out.K = R.ldlt().solve(B.transpose() * ric.X + Nn.transpose());
  out.closed_loop_poles = detail::eigenvalues(A - B * out.K);
  out.residual_rel = ric.residual_rel;
  return out;
}

LqrResult dlqr(const Mat& A, const Mat& B, const Mat& Q, const Mat& R, const Mat& N) {
  const auto ric = dare(A, B, Q, R, N);
  const Mat Nn = N.size() ? N : Mat::Zero(B.rows(), B.cols());
  LqrResult out;
  out.X = ric.X;
  const Mat Rt = R + B.transpose() * ric.X * B;
  out.K = Rt.ldlt().solve(B.transpose() * ric.X * A + Nn.transpose());
  out.closed_loop_poles = detail::eigenvalues(A - B * out.K);
  out.residual_rel = ric.residual_rel;
  return out;
}

namespace {
void check_noise(const Mat& A, const Mat& G, const Mat& C, const Mat& Qe, const Mat& Re) {
  detail::require_square(A, "/A");
  const auto n = A.rows();
  if (G.rows() != n) throw ConfigError("/G", "must have as many rows as A");
  detail::require_finite(G, "/G");
  if (C.cols() != n) throw ConfigError("/C", "must have as many columns as A");
  detail::require_finite(C, "/C");
  detail::require_dims(Qe, G.cols(), G.cols(), "/Qe");
  detail::require_symmetric(Qe, "/Qe");
  detail::require_dims(Re, C.rows(), C.rows(), "/Re");
  detail::require_spd(Re, "/Re");
}
}  // namespace

KalmanResult kalman(const Mat& A, const Mat& G, const Mat& C, const Mat& Qe, const Mat& Re,
                    const Mat& Ne) {
  check_noise(A, G, C, Qe, Re);
  Mat cross;
  if (Ne.size()) {
    detail::require_dims(Ne, G.cols(), C.rows(), "/Ne");
    cross = G * Ne;
  }
  // Dual regulator problem: (A', C', G Qe G', Re, G Ne).
  const Mat W = G * Qe * G.transpose();
  const auto ric = care(A.transpose(), C.transpose(), 0.5 * (W + W.transpose()), Re, cross);
  KalmanResult out;
  out.P = ric.X;
  const Mat S = out.P * C.transpose() + (cross.size() ? cross : Mat::Zero(A.rows(), C.rows()));
  out.L = Re.ldlt().solve(S.transpose()).transpose();
  out.estimator_poles = detail::eigenvalues(A - out.L * C);
  out.residual_rel = ric.residual_rel;
  return out;
}

KalmanResult dkalman(const Mat& A, const Mat& G, const Mat& C, const Mat& Qe, const Mat& Re) {
  check_noise(A, G, C, Qe, Re);
  const Mat W = G * Qe * G.transpose();
  const auto ric = dare(A.transpose(), C.transpose(), 0.5 * (W + W.transpose()), Re);
  KalmanResult out;
  out.P = ric.X;
  const Mat Sy = C * out.P * C.transpose() + Re;
  out.M = Sy.ldlt().solve(C * out.P).transpose();  // P C' Sy^-1
  out.L = A * out.M;
  out.estimator_poles = detail::eigenvalues(A - out.L * C);
  out.residual_rel = ric.residual_rel;
  return out;
}

}  // namespace amb::design
