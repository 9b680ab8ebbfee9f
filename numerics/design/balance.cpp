// Balancing and reduction; see balance.hpp.
#include "numerics/design/balance.hpp"

#include <cmath>
#include <limits>

#include "numerics/design/detail.hpp"
#include "numerics/design/lyapunov.hpp"
#include "numerics/design/slicot.hpp"

namespace amb::design {
namespace {

void check_sys(const StateSpace& s) { detail::require_state_space(s); }

// ||G1 - G2||_inf of two stable systems (AB13DD on the error system).
std::pair<double, double> hinf_difference(const Mat& A1, const Mat& B1, const Mat& C1, const Mat& D1,
                                          const Mat& A2, const Mat& B2, const Mat& C2, const Mat& D2) {
  const auto n1 = A1.rows(), n2 = A2.rows();
  StateSpace e;
  e.A = Mat::Zero(n1 + n2, n1 + n2);
  e.A.topLeftCorner(n1, n1) = A1;
  e.A.bottomRightCorner(n2, n2) = A2;
  e.B = Mat(n1 + n2, B1.cols());
  e.B << B1, B2;
  e.C = Mat(C1.rows(), n1 + n2);
  e.C << C1, -C2;
  e.D = D1 - D2;
  return hinf_norm(e);
}

}  // namespace

BalancedRealization balanced_realization(const StateSpace& sys) {
  check_sys(sys);
  const auto n = sys.A.rows();
  BalancedRealization out;
  if (n == 0) {
    out.sys = sys;
    out.T = out.Tinv = Mat(0, 0);
    out.hsv = Vec(0);
    return out;
  }
  const auto g = gramians(sys);
  Eigen::JacobiSVD<Mat> svd(g.Lo.transpose() * g.Lc, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Vec s = svd.singularValues();
  double smax = 0, smin = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < s.size(); ++i) {
    smax = std::max(smax, s[i]);
    smin = std::min(smin, s[i]);
  }
  if (!(smin > 1e-14 * smax)) {
    throw NumericError("balanced_realization: system is not minimal to working precision "
                       "(smallest Hankel singular value " + std::to_string(smin) +
                       " vs largest " + std::to_string(smax) + "); use reduce()");
  }
  const Vec sm12 = s.cwiseSqrt().cwiseInverse();
  out.T = g.Lc * svd.matrixV() * sm12.asDiagonal();
  out.Tinv = sm12.asDiagonal() * svd.matrixU().transpose() * g.Lo.transpose();
  out.hsv = s;
  out.sys.A = out.Tinv * sys.A * out.T;
  out.sys.B = out.Tinv * sys.B;
  out.sys.C = sys.C * out.T;
  out.sys.D = sys.D;
  out.sys.input_names = sys.input_names;
  out.sys.output_names = sys.output_names;
  const Mat Wcb = out.Tinv * g.Wc * out.Tinv.transpose();
  const Mat Wob = out.T.transpose() * g.Wo * out.T;
  const Mat S = s.asDiagonal();
  out.balance_error = std::max((Wcb - S).norm(), (Wob - S).norm()) / smax;
  return out;
}

Vec hankel_singular_values(const StateSpace& sys) {
  check_sys(sys);
  if (sys.A.rows() == 0) return Vec(0);
  const auto g = gramians(sys);
  return Eigen::JacobiSVD<Mat>(g.Lo.transpose() * g.Lc).singularValues();
}

Vec hankel_singular_values(const DiscreteStateSpace& sys) {
  if (sys.A.rows() == 0) return Vec(0);
  const auto g = gramians(sys);
  return Eigen::JacobiSVD<Mat>(g.Lo.transpose() * g.Lc).singularValues();
}

std::pair<double, double> hinf_norm(const StateSpace& sys) {
  check_sys(sys);
  const auto r = slicot::ab13dd(slicot::Time::kContinuous, sys.A, sys.B, sys.C, sys.D, 1e-10);
  return {r.norm, r.peak_freq_rad};
}

std::pair<double, double> hinf_norm(const DiscreteStateSpace& sys) {
  const auto r = slicot::ab13dd(slicot::Time::kDiscrete, sys.A, sys.B, sys.C, sys.D, 1e-10);
  return {r.norm, sys.ts_s > 0 ? r.peak_freq_rad / sys.ts_s : r.peak_freq_rad};
}

namespace {
/// The reduced system as a ReductionResult: its matrices, the full system's
/// channel names, and the Hankel singular values.
template <class Reduced>
ReductionResult reduced_result(const StateSpace& sys, const Reduced& red) {
  ReductionResult out;
  out.sys.A = red.A;
  out.sys.B = red.B;
  out.sys.C = red.C;
  out.sys.D = red.D;
  out.sys.input_names = sys.input_names;
  out.sys.output_names = sys.output_names;
  out.hsv = red.hsv;
  return out;
}
}  // namespace

ReductionResult reduce(const StateSpace& sys, Eigen::Index order, ReductionMethod method) {
  check_sys(sys);
  const auto n = sys.A.rows();
  if (order < 0 || order > n) throw ConfigError("/order", "must be in [0, n]");
  const int ord = static_cast<int>(order);
  const auto red = method == ReductionMethod::kSingularPerturbation
                       ? slicot::ab09bd(slicot::Time::kContinuous, sys.A, sys.B, sys.C, sys.D, ord,
                                        /*equilibrate=*/true)
                       : slicot::ab09ad(slicot::Time::kContinuous, sys.A, sys.B, sys.C, sys.D, ord,
                                        /*equilibrate=*/true);
  ReductionResult out = reduced_result(sys, red);
  out.error_bound = 2.0 * red.hsv.tail(n - red.order).sum();
  const auto h = hinf_difference(sys.A, sys.B, sys.C, sys.D, red.A, red.B, red.C, red.D);
  out.hinf_error = h.first;
  out.hinf_error_freq_rad_s = h.second;
  return out;
}

ReductionResult reduce_stable_part(const StateSpace& sys, Eigen::Index order, ReductionMethod method) {
  check_sys(sys);
  const auto n = sys.A.rows();
  if (order < 0 || order > n) throw ConfigError("/order", "must be in [0, n]");
  const bool spa = method == ReductionMethod::kSingularPerturbation;
  auto run = [&](int ord) {
    return spa ? slicot::ab09nd(slicot::Time::kContinuous, sys.A, sys.B, sys.C, sys.D, ord, true)
               : slicot::ab09md(slicot::Time::kContinuous, sys.A, sys.B, sys.C, sys.D, ord, true);
  };
  const auto red = run(static_cast<int>(order));
  if (red.order_raised)
    throw ConfigError("/order", "the system has " + std::to_string(red.unstable_order) +
                                    " unstable poles, which are kept: the order must be at least that");
  ReductionResult out = reduced_result(sys, red);
  out.unstable_order = red.unstable_order;
  const auto nu = red.unstable_order, nsr = red.order - nu;
  out.error_bound = 2.0 * red.hsv.tail(red.stable_order - nsr).sum();
  // The stable part of G in the same decomposition (nothing discarded but
  // states of zero hsv), so that the error system G_s - G_sr is stable.
  const auto full = run(static_cast<int>(n));
  const auto nsf = full.order - nu;
  const auto h = hinf_difference(full.A.bottomRightCorner(nsf, nsf), full.B.bottomRows(nsf),
                                 full.C.rightCols(nsf), full.D, red.A.bottomRightCorner(nsr, nsr),
                                 red.B.bottomRows(nsr), red.C.rightCols(nsr), red.D);
  out.hinf_error = h.first;
  out.hinf_error_freq_rad_s = h.second;
  return out;
}

}  // namespace amb::design
