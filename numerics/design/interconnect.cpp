// Interconnections and frequency responses; see interconnect.hpp.
#include "numerics/design/interconnect.hpp"

#include <cmath>
#include <string>
#include <type_traits>

#include "numerics/design/detail.hpp"

namespace amb::design {
namespace {

template <class S>
void check(const S& s, const std::string& who) {
  const auto n = s.A.rows();
  if (s.A.cols() != n || s.B.rows() != n || s.C.cols() != n || s.D.rows() != s.C.rows() ||
      s.D.cols() != s.B.cols()) {
    throw ConfigError("/" + who, "inconsistent state-space dimensions");
  }
}

void check_ts(const DiscreteStateSpace& a, const DiscreteStateSpace& b, const std::string& who) {
  if (std::abs(a.ts_s - b.ts_s) > 1e-12 * std::max(a.ts_s, b.ts_s)) {
    throw ConfigError("/" + who, "sample times differ");
  }
}
void check_ts(const StateSpace&, const StateSpace&, const std::string&) {}

template <class S>
S make_like(const S& a) {
  S out;
  if constexpr (std::is_same_v<S, DiscreteStateSpace>) out.ts_s = a.ts_s;
  return out;
}

template <class S>
S series_t(const S& s1, const S& s2) {
  check(s1, "series");
  check(s2, "series");
  check_ts(s1, s2, "series");
  if (s1.C.rows() != s2.B.cols()) throw ConfigError("/series", "sys1 outputs != sys2 inputs");
  const auto n1 = s1.A.rows(), n2 = s2.A.rows();
  S o = make_like(s1);
  o.A = Mat::Zero(n1 + n2, n1 + n2);
  o.A.topLeftCorner(n1, n1) = s1.A;
  o.A.bottomLeftCorner(n2, n1) = s2.B * s1.C;
  o.A.bottomRightCorner(n2, n2) = s2.A;
  o.B = Mat(n1 + n2, s1.B.cols());
  o.B.topRows(n1) = s1.B;
  o.B.bottomRows(n2) = s2.B * s1.D;
  o.C = Mat(s2.C.rows(), n1 + n2);
  o.C.leftCols(n1) = s2.D * s1.C;
  o.C.rightCols(n2) = s2.C;
  o.D = s2.D * s1.D;
  o.input_names = s1.input_names;
  o.output_names = s2.output_names;
  return o;
}

template <class S>
S parallel_t(const S& s1, const S& s2) {
  check(s1, "parallel");
  check(s2, "parallel");
  check_ts(s1, s2, "parallel");
  if (s1.B.cols() != s2.B.cols() || s1.C.rows() != s2.C.rows()) {
    throw ConfigError("/parallel", "systems must have the same inputs and outputs");
  }
  const auto n1 = s1.A.rows(), n2 = s2.A.rows();
  S o = make_like(s1);
  o.A = Mat::Zero(n1 + n2, n1 + n2);
  o.A.topLeftCorner(n1, n1) = s1.A;
  o.A.bottomRightCorner(n2, n2) = s2.A;
  o.B = Mat(n1 + n2, s1.B.cols());
  o.B << s1.B, s2.B;
  o.C = Mat(s1.C.rows(), n1 + n2);
  o.C << s1.C, s2.C;
  o.D = s1.D + s2.D;
  o.input_names = s1.input_names;
  o.output_names = s1.output_names;
  return o;
}

template <class S>
S feedback_t(const S& s1, const S& s2, int sign) {
  check(s1, "feedback");
  check(s2, "feedback");
  check_ts(s1, s2, "feedback");
  if (sign != 1 && sign != -1) throw ConfigError("/feedback", "sign must be +1 or -1");
  const auto ny = s1.C.rows(), nu = s1.B.cols();
  if (s2.B.cols() != ny || s2.C.rows() != nu) {
    throw ConfigError("/feedback", "sys2 must map the outputs of sys1 to its inputs");
  }
  const double sg = sign;
  // e = u + sg (C2 x2 + D2 y),  y = C1 x1 + D1 e
  //  => (I - sg D2 D1) e = u + sg C2 x2 + sg D2 C1 x1
  const Mat M = Mat::Identity(nu, nu) - sg * s2.D * s1.D;
  Eigen::PartialPivLU<Mat> lu(M);
  if (nu > 0 && (lu.rcond() < 1e-12 || !std::isfinite(lu.rcond()))) {
    throw ConfigError("/feedback",
                      "algebraic loop is ill-posed: I - sign*D2*D1 is singular");
  }
  const Mat Mi = nu > 0 ? Mat(lu.inverse()) : Mat(0, 0);
  const auto n1 = s1.A.rows(), n2 = s2.A.rows();
  // e = Mi u + Mi sg (D2 C1 x1 + C2 x2)
  const Mat Ex1 = Mi * (sg * s2.D * s1.C);
  const Mat Ex2 = Mi * (sg * s2.C);
  const Mat& Eu = Mi;
  // y = C1 x1 + D1 e
  const Mat Yx1 = s1.C + s1.D * Ex1;
  const Mat Yx2 = s1.D * Ex2;
  const Mat Yu = s1.D * Eu;
  S o = make_like(s1);
  o.A = Mat(n1 + n2, n1 + n2);
  o.A.topLeftCorner(n1, n1) = s1.A + s1.B * Ex1;
  o.A.topRightCorner(n1, n2) = s1.B * Ex2;
  o.A.bottomLeftCorner(n2, n1) = s2.B * Yx1;
  o.A.bottomRightCorner(n2, n2) = s2.A + s2.B * Yx2;
  o.B = Mat(n1 + n2, nu);
  o.B.topRows(n1) = s1.B * Eu;
  o.B.bottomRows(n2) = s2.B * Yu;
  o.C = Mat(ny, n1 + n2);
  o.C.leftCols(n1) = Yx1;
  o.C.rightCols(n2) = Yx2;
  o.D = Yu;
  o.input_names = s1.input_names;
  o.output_names = s1.output_names;
  return o;
}

template <class S>
S append_t(const S& s1, const S& s2) {
  check(s1, "append");
  check(s2, "append");
  check_ts(s1, s2, "append");
  const auto n1 = s1.A.rows(), n2 = s2.A.rows();
  const auto m1 = s1.B.cols(), m2 = s2.B.cols(), p1 = s1.C.rows(), p2 = s2.C.rows();
  S o = make_like(s1);
  o.A = Mat::Zero(n1 + n2, n1 + n2);
  o.A.topLeftCorner(n1, n1) = s1.A;
  o.A.bottomRightCorner(n2, n2) = s2.A;
  o.B = Mat::Zero(n1 + n2, m1 + m2);
  o.B.topLeftCorner(n1, m1) = s1.B;
  o.B.bottomRightCorner(n2, m2) = s2.B;
  o.C = Mat::Zero(p1 + p2, n1 + n2);
  o.C.topLeftCorner(p1, n1) = s1.C;
  o.C.bottomRightCorner(p2, n2) = s2.C;
  o.D = Mat::Zero(p1 + p2, m1 + m2);
  o.D.topLeftCorner(p1, m1) = s1.D;
  o.D.bottomRightCorner(p2, m2) = s2.D;
  return o;
}

template <class S>
S select_t(const S& s, const std::vector<Eigen::Index>& outs,
           const std::vector<Eigen::Index>& ins) {
  check(s, "select");
  S o = make_like(s);
  o.A = s.A;
  o.B = Mat(s.A.rows(), static_cast<Eigen::Index>(ins.size()));
  o.C = Mat(static_cast<Eigen::Index>(outs.size()), s.A.rows());
  o.D = Mat(o.C.rows(), o.B.cols());
  for (std::size_t j = 0; j < ins.size(); ++j) {
    if (ins[j] < 0 || ins[j] >= s.B.cols()) throw ConfigError("/select/inputs", "out of range");
    o.B.col(static_cast<Eigen::Index>(j)) = s.B.col(ins[j]);
  }
  for (std::size_t i = 0; i < outs.size(); ++i) {
    if (outs[i] < 0 || outs[i] >= s.C.rows()) throw ConfigError("/select/outputs", "out of range");
    o.C.row(static_cast<Eigen::Index>(i)) = s.C.row(outs[i]);
    for (std::size_t j = 0; j < ins.size(); ++j) {
      o.D(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = s.D(outs[i], ins[j]);
    }
  }
  return o;
}

}  // namespace

StateSpace series(const StateSpace& a, const StateSpace& b) { return series_t(a, b); }
DiscreteStateSpace series(const DiscreteStateSpace& a, const DiscreteStateSpace& b) {
  return series_t(a, b);
}
StateSpace parallel(const StateSpace& a, const StateSpace& b) { return parallel_t(a, b); }
DiscreteStateSpace parallel(const DiscreteStateSpace& a, const DiscreteStateSpace& b) {
  return parallel_t(a, b);
}
StateSpace feedback(const StateSpace& a, const StateSpace& b, int sign) {
  return feedback_t(a, b, sign);
}
DiscreteStateSpace feedback(const DiscreteStateSpace& a, const DiscreteStateSpace& b, int sign) {
  return feedback_t(a, b, sign);
}
StateSpace append(const StateSpace& a, const StateSpace& b) { return append_t(a, b); }
DiscreteStateSpace append(const DiscreteStateSpace& a, const DiscreteStateSpace& b) {
  return append_t(a, b);
}
StateSpace select(const StateSpace& s, const std::vector<Eigen::Index>& o,
                  const std::vector<Eigen::Index>& i) {
  return select_t(s, o, i);
}
DiscreteStateSpace select(const DiscreteStateSpace& s, const std::vector<Eigen::Index>& o,
                          const std::vector<Eigen::Index>& i) {
  return select_t(s, o, i);
}

StateSpace static_gain(const Mat& K) {
  StateSpace s;
  s.A = Mat(0, 0);
  s.B = Mat(0, K.cols());
  s.C = Mat(K.rows(), 0);
  s.D = K;
  return s;
}

DiscreteStateSpace static_gain(const Mat& K, double ts_s) {
  DiscreteStateSpace s;
  s.A = Mat(0, 0);
  s.B = Mat(0, K.cols());
  s.C = Mat(K.rows(), 0);
  s.D = K;
  s.ts_s = ts_s;
  return s;
}

HessenbergEvaluator::HessenbergEvaluator(const Mat& A, const Mat& B, const Mat& C, const Mat& D)
    : D_(D) {
  const auto n = A.rows();
  if (A.cols() != n || B.rows() != n || C.cols() != n || D.rows() != C.rows() ||
      D.cols() != B.cols()) {
    throw ConfigError("/sys", "inconsistent state-space dimensions");
  }
  if (n == 0) {
    H_ = CMat(0, 0);
    B_ = CMat(0, B.cols());
    C_ = CMat(C.rows(), 0);
    return;
  }
  Eigen::HessenbergDecomposition<Mat> hd(A);
  const Mat Q = hd.matrixQ();
  Mat H = hd.matrixH();
  // matrixH() leaves rounding garbage below the subdiagonal at exactly zero
  // already; enforce it so the elimination below may rely on it.
  for (Eigen::Index j = 0; j < n; ++j)
    for (Eigen::Index i = j + 2; i < n; ++i) H(i, j) = 0.0;
  H_ = H.cast<cdouble>();
  B_ = (Q.transpose() * B).cast<cdouble>();
  C_ = (C * Q).cast<cdouble>();
}

CMat HessenbergEvaluator::at(cdouble s) const {
  const auto n = H_.rows();
  const auto m = B_.cols();
  if (n == 0) return D_.cast<cdouble>();
  // Solve (s I - H) X = B' by Gaussian elimination on the Hessenberg matrix:
  // at step k only rows k and k+1 interact (partial pivoting between them),
  // O(n^2) for the factorisation and O(n^2 m) for the right-hand sides.
  Eigen::Matrix<cdouble, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> M = -H_;
  M.diagonal().array() += s;
  Eigen::Matrix<cdouble, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> X = B_;
  for (Eigen::Index k = 0; k + 1 < n; ++k) {
    cdouble* rk = &M(k, 0);
    cdouble* rk1 = &M(k + 1, 0);
    if (std::norm(rk1[k]) > std::norm(rk[k])) {
      for (Eigen::Index j = k; j < n; ++j) std::swap(rk[j], rk1[j]);
      X.row(k).swap(X.row(k + 1));
    }
    if (rk[k] == cdouble(0)) continue;
    const cdouble l = rk1[k] / rk[k];
    if (l != cdouble(0)) {
      for (Eigen::Index j = k + 1; j < n; ++j) rk1[j] -= l * rk[j];
      X.row(k + 1) -= l * X.row(k);
    }
    rk1[k] = 0;
  }
  double dmax = 0;
  for (Eigen::Index k = 0; k < n; ++k) dmax = std::max(dmax, std::abs(M(k, k)));
  for (Eigen::Index k = n - 1; k >= 0; --k) {
    if (std::abs(M(k, k)) <= 1e-15 * dmax || M(k, k) == cdouble(0)) {
      throw NumericError("frequency response: evaluation point is (numerically) a pole");
    }
    const cdouble* rk = &M(k, 0);
    for (Eigen::Index j = k + 1; j < n; ++j) X.row(k) -= rk[j] * X.row(j);
    X.row(k) /= rk[k];
  }
  (void)m;
  return C_ * X + D_.cast<cdouble>();
}

std::vector<CMat> frequency_response(const StateSpace& sys, const Vec& omega) {
  HessenbergEvaluator ev(sys.A, sys.B, sys.C, sys.D);
  std::vector<CMat> out;
  out.reserve(static_cast<std::size_t>(omega.size()));
  for (Eigen::Index i = 0; i < omega.size(); ++i) out.push_back(ev.at(cdouble(0, omega(i))));
  return out;
}

std::vector<CMat> frequency_response(const DiscreteStateSpace& sys, const Vec& omega) {
  if (!(sys.ts_s > 0)) throw ConfigError("/ts_s", "discrete system needs ts_s > 0");
  HessenbergEvaluator ev(sys.A, sys.B, sys.C, sys.D);
  std::vector<CMat> out;
  out.reserve(static_cast<std::size_t>(omega.size()));
  for (Eigen::Index i = 0; i < omega.size(); ++i) {
    out.push_back(ev.at(std::polar(1.0, omega(i) * sys.ts_s)));
  }
  return out;
}

Vec logspace_grid(double w_lo, double w_hi, Eigen::Index n) {
  if (!(w_lo > 0) || !(w_hi > w_lo) || n < 2) {
    throw ConfigError("/grid", "need 0 < w_lo < w_hi and n >= 2");
  }
  Vec w(n);
  const double a = std::log(w_lo), b = std::log(w_hi);
  for (Eigen::Index i = 0; i < n; ++i) {
    w(i) = std::exp(a + (b - a) * static_cast<double>(i) / static_cast<double>(n - 1));
  }
  w(n - 1) = w_hi;
  return w;
}

}  // namespace amb::design
