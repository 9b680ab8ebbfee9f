// Discretisation; see discretize.hpp.
#include "numerics/design/discretize.hpp"

#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>

#include "numerics/design/detail.hpp"

namespace amb::design {
namespace {

void check_sys(const StateSpace& s) { detail::require_state_space(s); }

void check_ts(double ts_s) {
  if (!std::isfinite(ts_s) || ts_s <= 0) throw ConfigError("/ts_s", "must be finite and > 0");
}

/// [e^{Ah}, int_0^h e^{As} ds B] from one augmented exponential.
std::pair<Mat, Mat> phi_gamma(const Mat& A, const Mat& B, double h) {
  const auto n = A.rows(), m = B.cols();
  Mat M = Mat::Zero(n + m, n + m);
  M.topLeftCorner(n, n) = A * h;
  M.topRightCorner(n, m) = B * h;
  const Mat E = M.exp();
  return {E.topLeftCorner(n, n), E.topRightCorner(n, m)};
}

DiscreteStateSpace with_names(DiscreteStateSpace d, const StateSpace& s) {
  d.input_names = s.input_names;
  d.output_names = s.output_names;
  return d;
}

}  // namespace

DiscreteStateSpace c2d_zoh(const StateSpace& sys, double ts_s) {
  check_sys(sys);
  check_ts(ts_s);
  DiscreteStateSpace d;
  auto [phi, gam] = phi_gamma(sys.A, sys.B, ts_s);
  d.A = phi;
  d.B = gam;
  d.C = sys.C;
  d.D = sys.D;
  d.ts_s = ts_s;
  return with_names(std::move(d), sys);
}

DiscreteStateSpace c2d_tustin(const StateSpace& sys, double ts_s, double prewarp_rad_s) {
  check_sys(sys);
  check_ts(ts_s);
  if (!std::isfinite(prewarp_rad_s) || prewarp_rad_s < 0 || prewarp_rad_s >= kPi / ts_s) {
    throw ConfigError("/prewarp_rad_s", "must be in [0, pi/ts_s) (below the Nyquist frequency)");
  }
  const double c = prewarp_rad_s > 0 ? prewarp_rad_s / std::tan(prewarp_rad_s * ts_s / 2)
                                     : 2.0 / ts_s;
  const auto n = sys.A.rows();
  const Mat IminusA = Mat::Identity(n, n) - sys.A / c;
  Eigen::PartialPivLU<Mat> lu(IminusA);
  if (n > 0 && std::abs(lu.determinant()) == 0.0) {
    throw NumericError("c2d_tustin: I - A/c is singular (a continuous pole at s = c)");
  }
  if (n > 0 && lu.rcond() < 1e-14) {
    throw NumericError("c2d_tustin: I - A/c is numerically singular (pole near s = c)");
  }
  const double g = std::sqrt(2.0 / c);
  DiscreteStateSpace d;
  d.ts_s = ts_s;
  const Mat invB = lu.solve(sys.B);
  d.A = lu.solve(Mat::Identity(n, n) + sys.A / c);
  d.B = g * invB;
  // C (I - A/c)^-1 = ((I - A/c)^-T C')'
  d.C = g * Eigen::PartialPivLU<Mat>(IminusA.transpose()).solve(sys.C.transpose()).transpose();
  d.D = sys.D + sys.C * invB / c;
  return with_names(std::move(d), sys);
}

DiscreteStateSpace c2d_zoh_delay(const StateSpace& sys, double ts_s, double delay_s) {
  check_sys(sys);
  check_ts(ts_s);
  if (!std::isfinite(delay_s) || delay_s < 0) throw ConfigError("/delay_s", "must be >= 0");
  if (delay_s == 0) return c2d_zoh(sys, ts_s);
  auto dsteps = static_cast<Eigen::Index>(std::floor(delay_s / ts_s));
  double f = delay_s - static_cast<double>(dsteps) * ts_s;
  if (f < 1e-12 * ts_s) f = 0;
  if (f > ts_s * (1 - 1e-12)) {  // rounding put us just below an integer number of samples
    f = 0;
    ++dsteps;
  }
  const auto n = sys.A.rows(), nu = sys.B.cols(), ny = sys.C.rows();
  const bool frac = f > 0;
  const Eigen::Index nd = dsteps + (frac ? 1 : 0);  // length of the u shift register
  auto [phi, gam0] = phi_gamma(sys.A, sys.B, ts_s - f);
  Mat Phi = phi * Mat::Identity(n, n);
  Mat Gamma0 = gam0;
  Mat Gamma1 = Mat::Zero(n, nu);
  if (frac) {
    auto [phi_f, gam_f] = phi_gamma(sys.A, sys.B, f);
    Phi = phi * phi_f;          // e^{A(T-f)} e^{Af} = e^{AT}
    Gamma1 = phi * gam_f;       // e^{A(T-f)} int_0^f e^{As} ds B
  }
  const Eigen::Index N = n + nd * nu;
  DiscreteStateSpace d;
  d.ts_s = ts_s;
  d.A = Mat::Zero(N, N);
  d.B = Mat::Zero(N, nu);
  d.C = Mat::Zero(ny, N);
  d.D = Mat::Zero(ny, nu);
  d.A.topLeftCorner(n, n) = Phi;
  // register block i (1-based) holds u[k-i], at rows n + (i-1) nu.
  auto reg = [&](Eigen::Index i) { return n + (i - 1) * nu; };
  // u[k-d] term (Gamma0): the input itself when d == 0.
  if (dsteps == 0) {
    d.B.topRows(n) = Gamma0;
  } else {
    d.A.block(0, reg(dsteps), n, nu) = Gamma0;
  }
  if (frac) d.A.block(0, reg(dsteps + 1), n, nu) = Gamma1;
  // shift register: r1[k+1] = u[k], r_{i+1}[k+1] = r_i[k]
  d.B.block(reg(1), 0, nu, nu).setIdentity();
  for (Eigen::Index i = 1; i < nd; ++i) {
    d.A.block(reg(i + 1), reg(i), nu, nu).setIdentity();
  }
  d.C.leftCols(n) = sys.C;
  const Eigen::Index dd = frac ? dsteps + 1 : dsteps;  // which past input is active at t = kT
  if (dd == 0) {
    d.D = sys.D;
  } else {
    d.C.block(0, reg(dd), ny, nu) += sys.D;
  }
  return with_names(std::move(d), sys);
}

}  // namespace amb::design
