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
  ReductionResult out;
  out.sys.A = red.A;
  out.sys.B = red.B;
  out.sys.C = red.C;
  out.sys.D = red.D;
  out.sys.input_names = sys.input_names;
  out.sys.output_names = sys.output_names;
  out.hsv = red.hsv;
  out.error_bound = 2.0 * red.hsv.tail(n - red.order).sum();
  // Error system G - Gr.
  const auto nr = red.A.rows();
  StateSpace e;
  e.A = Mat::Zero(n + nr, n + nr);
  e.A.topLeftCorner(n, n) = sys.A;
  e.A.bottomRightCorner(nr, nr) = red.A;
  e.B = Mat(n + nr, sys.B.cols());
  e.B << sys.B, red.B;
  e.C = Mat(sys.C.rows(), n + nr);
  e.C << sys.C, -red.C;
  e.D = sys.D - red.D;
  const auto h = hinf_norm(e);
  out.hinf_error = h.first;
  out.hinf_error_freq_rad_s = h.second;
  return out;
}

}  // namespace amb::design
