// Riccati equations: TB01ID scaling, SB02OD, residual in original
// coordinates, optional Newton correction. See riccati.hpp.
#include "numerics/design/riccati.hpp"

#include "numerics/design/detail.hpp"
#include "numerics/design/lyapunov.hpp"
#include "numerics/design/slicot.hpp"

namespace amb::design {
namespace {

struct Checked {
  Mat N;
};

Checked check_args(const Mat& A, const Mat& B, const Mat& Q, const Mat& R, const Mat& N) {
  detail::require_square(A, "/A");
  const auto n = A.rows();
  if (B.rows() != n) throw ConfigError("/B", "must have as many rows as A");
  detail::require_finite(B, "/B");
  const auto m = B.cols();
  detail::require_dims(Q, n, n, "/Q");
  detail::require_symmetric(Q, "/Q");
  detail::require_dims(R, m, m, "/R");
  detail::require_spd(R, "/R");
  Checked c;
  if (N.size() == 0) {
    c.N = Mat::Zero(n, m);
  } else {
    detail::require_dims(N, n, m, "/N");
    c.N = N;
  }
  return c;
}

constexpr double kNewtonThreshold = 1e-13;
// SB02MD forms G = B R^-1 B': with cond(R) below 1e6 that costs at most ~6
// digits of G's last bits, which the residual check and the Newton step
// recover; beyond it SB02OD's pencil keeps R unfactored.
constexpr double kSchurMinRcond = 1e-6;

// Reciprocal 2-norm condition number of a symmetric positive definite R.
double rcond_spd(const Mat& R) {
  if (R.size() == 0) return 0.0;
  const Eigen::SelfAdjointEigenSolver<Mat> es(R, Eigen::EigenvaluesOnly);
  const double hi = es.eigenvalues().maxCoeff(), lo = es.eigenvalues().minCoeff();
  return hi > 0 && lo > 0 ? lo / hi : 0.0;
}

}  // namespace

double care_residual(const Mat& A, const Mat& B, const Mat& Q, const Mat& R, const Mat& N,
                     const Mat& X) {
  const Mat Nn = N.size() ? N : Mat::Zero(B.rows(), B.cols());
  const Mat AtX = A.transpose() * X;
  const Mat XA = X * A;
  const Mat S = X * B + Nn;
  const Mat G = S * R.ldlt().solve(S.transpose());
  const Mat res = AtX + XA - G + Q;
  const double den = AtX.norm() + XA.norm() + G.norm() + Q.norm();
  return den > 0 ? res.norm() / den : res.norm();
}

double dare_residual(const Mat& A, const Mat& B, const Mat& Q, const Mat& R, const Mat& N,
                     const Mat& X) {
  const Mat Nn = N.size() ? N : Mat::Zero(B.rows(), B.cols());
  const Mat AtXA = A.transpose() * X * A;
  const Mat S = A.transpose() * X * B + Nn;
  const Mat Rt = R + B.transpose() * X * B;
  const Mat G = S * Rt.ldlt().solve(S.transpose());
  const Mat res = AtXA - X - G + Q;
  const double den = AtXA.norm() + X.norm() + G.norm() + Q.norm();
  return den > 0 ? res.norm() / den : res.norm();
}

namespace {

// Both equations: balance with TB01ID (x = D xs: As = D^-1 A D, Bs = D^-1 B,
// Qs = D Q D, Ns = D N, X = D^-1 Xs D^-1), solve with SB02OD, and when the
// residual in the original coordinates exceeds the threshold take one Newton
// step, solved in the scaled coordinates (congruence by D):
//   continuous (Newton-Kleinman): K = R^-1 (XB + N)', Ac = A - B K,
//                                 Ac' E + E Ac + Res(X) = 0;
//   discrete (Newton-Hewer):      K = (R + B'XB)^-1 (B'XA + N'), Ac = A - B K,
//                                 Ac' E Ac - E + Res(X) = 0.
RiccatiResult solve_riccati(slicot::Time time, const Mat& A, const Mat& B, const Mat& Q, const Mat& R,
                            const Mat& N_in) {
  const bool continuous = time == slicot::Time::kContinuous;
  const Mat N = check_args(A, B, Q, R, N_in).N;
  const Vec d = slicot::tb01id(A, B, detail::sqrt_factor(Q));
  const Vec di = d.cwiseInverse();
  const Mat As = di.asDiagonal() * A * d.asDiagonal();
  const Mat Bs = di.asDiagonal() * B;
  const Mat Qs = d.asDiagonal() * Q * d.asDiagonal();
  const Mat Ns = d.asDiagonal() * N;
  const bool has_n = N_in.size() != 0 && N.norm() > 0;
  // The route by problem: the Schur method (SB02MD) on the Hamiltonian where
  // it is as accurate as the deflating subspaces of SB02OD -- continuous, no
  // cross term, R well conditioned (G = B R^-1 B' is then formed without
  // loss) -- and SB02OD otherwise. Either way the residual is checked below
  // and a Newton step taken when it is large.
  const bool schur = continuous && !has_n && rcond_spd(R) > kSchurMinRcond;
  auto sol = schur ? slicot::sb02md(As, detail::symmetrized(Mat(Bs * R.ldlt().solve(Bs.transpose()))), Qs)
                   : slicot::sb02od(time, As, Bs, Qs, R, has_n ? Ns : Mat());
  auto residual = [&](const Mat& X) {
    return continuous ? care_residual(A, B, Q, R, N, X) : dare_residual(A, B, Q, R, N, X);
  };
  RiccatiResult out;
  out.route = schur ? "SB02MD" : "SB02OD";
  out.X = detail::symmetrized(di.asDiagonal() * sol.X * di.asDiagonal());
  out.closed_loop_poles = sol.closed_loop_poles;
  out.residual_rel = residual(out.X);
  if (out.residual_rel <= kNewtonThreshold) return out;
  const Mat X = out.X;
  const Mat Rt = continuous ? R : Mat(R + B.transpose() * X * B);
  const Mat S = continuous ? Mat(X * B + N) : Mat(A.transpose() * X * B + N);
  const Mat K = Rt.ldlt().solve(S.transpose());
  const Mat Ac = A - B * K;
  const Mat G = S * Rt.ldlt().solve(S.transpose());
  const Mat res = continuous ? Mat(A.transpose() * X + X * A - G + Q) : Mat(A.transpose() * X * A - X - G + Q);
  const Mat Acs = di.asDiagonal() * Ac * d.asDiagonal();
  const Mat ress = detail::symmetrized(d.asDiagonal() * res * d.asDiagonal());  // symmetric up to rounding
  try {
    // lyap solves M E + E M' + Q = 0 and dlyap M E M' - E + Q = 0; here M = Ac'.
    const Mat Es = continuous ? lyap(Acs.transpose(), ress).X : dlyap(Acs.transpose(), ress).X;
    const Mat X2 = detail::symmetrized(X + di.asDiagonal() * Es * di.asDiagonal());
    const double r2 = residual(X2);
    if (r2 < out.residual_rel) {
      out.X = X2;
      out.residual_rel = r2;
    }
  } catch (const NumericError&) {
    // keep the SB02OD solution; its residual is reported honestly
  }
  return out;
}

}  // namespace

RiccatiResult care(const Mat& A, const Mat& B, const Mat& Q, const Mat& R, const Mat& N_in) {
  return solve_riccati(slicot::Time::kContinuous, A, B, Q, R, N_in);
}

RiccatiResult dare(const Mat& A, const Mat& B, const Mat& Q, const Mat& R, const Mat& N_in) {
  return solve_riccati(slicot::Time::kDiscrete, A, B, Q, R, N_in);
}

}  // namespace amb::design
