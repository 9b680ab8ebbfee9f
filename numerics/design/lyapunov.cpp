// Lyapunov equations and Gramians; see lyapunov.hpp.
#include "numerics/design/lyapunov.hpp"

#include "numerics/design/detail.hpp"
#include "numerics/design/slicot.hpp"

namespace amb::design {
namespace {

void check(const Mat& A, const Mat& Q) {
  detail::require_square(A, "/A");
  detail::require_dims(Q, A.rows(), A.rows(), "/Q");
  detail::require_symmetric(Q, "/Q");
}

LyapunovResult solve(slicot::Time time, const Mat& A, const Mat& Q) {
  check(A, Q);
  const auto n = A.rows();
  const Vec d = slicot::tb01id(A, detail::sqrt_factor(Q).transpose(), Mat(0, n));
  const Vec di = d.cwiseInverse();
  // X transforms like a covariance: X = D Xs D.
  const Mat As = di.asDiagonal() * A * d.asDiagonal();
  const Mat Qs = di.asDiagonal() * Q * di.asDiagonal();
  const Mat Xs = slicot::sb03md(time, As, -Qs, /*transpose_a=*/true);
  LyapunovResult out;
  out.X = d.asDiagonal() * Xs * d.asDiagonal();
  out.X = detail::symmetrized(out.X);
  if (time == slicot::Time::kContinuous) {
    const Mat AX = A * out.X;
    const Mat res = AX + AX.transpose() + Q;
    const double den = 2 * AX.norm() + Q.norm();
    out.residual_rel = den > 0 ? res.norm() / den : res.norm();
  } else {
    const Mat AXA = A * out.X * A.transpose();
    const Mat res = AXA - out.X + Q;
    const double den = AXA.norm() + out.X.norm() + Q.norm();
    out.residual_rel = den > 0 ? res.norm() / den : res.norm();
  }
  return out;
}

GramianResult gram(slicot::Time time, const Mat& A, const Mat& B, const Mat& C) {
  detail::require_square(A, "/A");
  const auto n = A.rows();
  if (B.rows() != n) throw ConfigError("/B", "must have as many rows as A");
  if (C.cols() != n) throw ConfigError("/C", "must have as many columns as A");
  detail::require_finite(B, "/B");
  detail::require_finite(C, "/C");
  const Vec d = slicot::tb01id(A, B, C);
  const Vec di = d.cwiseInverse();
  const Mat As = di.asDiagonal() * A * d.asDiagonal();
  const Mat Bs = di.asDiagonal() * B;
  const Mat Cs = C * d.asDiagonal();
  GramianResult g;
  const Mat Uc = slicot::sb03od(time, As, Bs, /*transpose=*/true);   // Wcs = Uc Uc'
  const Mat Uo = slicot::sb03od(time, As, Cs, /*transpose=*/false);  // Wos = Uo' Uo
  g.Lc = d.asDiagonal() * Uc;
  g.Lo = di.asDiagonal() * Uo.transpose();
  g.Wc = g.Lc * g.Lc.transpose();
  g.Wo = g.Lo * g.Lo.transpose();
  const Mat BB = B * B.transpose();
  const Mat CC = C.transpose() * C;
  if (time == slicot::Time::kContinuous) {
    const Mat AW = A * g.Wc;
    const Mat WA = g.Wo * A;
    g.residual_c = (AW + AW.transpose() + BB).norm() / std::max(2 * AW.norm() + BB.norm(), 1e-300);
    g.residual_o = (WA + WA.transpose() + CC).norm() / std::max(2 * WA.norm() + CC.norm(), 1e-300);
  } else {
    const Mat AWA = A * g.Wc * A.transpose();
    const Mat AtWA = A.transpose() * g.Wo * A;
    g.residual_c = (AWA - g.Wc + BB).norm() /
                   std::max(AWA.norm() + g.Wc.norm() + BB.norm(), 1e-300);
    g.residual_o = (AtWA - g.Wo + CC).norm() /
                   std::max(AtWA.norm() + g.Wo.norm() + CC.norm(), 1e-300);
  }
  return g;
}

}  // namespace

LyapunovResult lyap(const Mat& A, const Mat& Q) { return solve(slicot::Time::kContinuous, A, Q); }
LyapunovResult dlyap(const Mat& A, const Mat& Q) { return solve(slicot::Time::kDiscrete, A, Q); }

GramianResult gramians(const StateSpace& sys) {
  return gram(slicot::Time::kContinuous, sys.A, sys.B, sys.C);
}
GramianResult gramians(const DiscreteStateSpace& sys) {
  return gram(slicot::Time::kDiscrete, sys.A, sys.B, sys.C);
}

}  // namespace amb::design
