#include "numerics/calibration/least_squares.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unsupported/Eigen/NonLinearOptimization>

#include "rt/core/error.hpp"

namespace amb::calibration {

namespace {

Vec clamp(const Vec& x, const Vec& lo, const Vec& hi) { return x.cwiseMax(lo).cwiseMin(hi); }

// MINPACK's functor: residuals padded to at least n rows, Jacobian by
// differences on the clamped model.
struct Functor {
  using Scalar = double;
  using InputType = Vec;
  using ValueType = Vec;
  using JacobianType = Mat;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };

  const LeastSquaresProblem* p;
  Eigen::Index m = 0, rows = 0;
  mutable int evaluations = 0;
  mutable Vec last_x, last_r;  // MINPACK asks for df at the point it just evaluated

  int inputs() const { return static_cast<int>(p->x0.size()); }
  int values() const { return static_cast<int>(rows); }

  Vec eval(const Vec& x) const {
    const Vec xc = clamp(x, p->lower, p->upper);
    if (last_x.size() == xc.size() && last_x == xc) return last_r;
    ++evaluations;
    Vec r = p->residuals(xc);
    if (r.size() != m) throw NumericError("least squares: the residual count changed during the fit");
    if (!r.allFinite()) throw NumericError("least squares: the model gave a non-finite residual");
    last_x = xc;
    last_r = r;
    return r;
  }
  Vec padded(const Vec& r) const {
    Vec out = Vec::Zero(rows);
    out.head(m) = r;
    return out;
  }
  int operator()(const Vec& x, Vec& fvec) const {
    fvec = padded(eval(x));
    return 0;
  }
  int df(const Vec& x, Mat& fjac) const {
    const Vec xc = clamp(x, p->lower, p->upper);
    const Vec f0 = eval(xc);
    fjac = Mat::Zero(rows, x.size());
    fjac.topRows(m) = jacobian([this](const Vec& y) { return eval(y); }, xc, f0, p->lower, p->upper, p->step, false);
    return 0;
  }
};

}  // namespace

Mat jacobian(const std::function<Vec(const Vec&)>& f, const Vec& x, const Vec& fx, const Vec& lo, const Vec& hi,
             double step, bool central) {
  Mat J(fx.size(), x.size());
  for (Eigen::Index k = 0; k < x.size(); ++k) {
    const bool up = x(k) + step <= hi(k), down = x(k) - step >= lo(k);
    Vec a = x, b = x;
    if (central && up && down) {
      a(k) += step;
      b(k) -= step;
      J.col(k) = (f(a) - f(b)) / (2 * step);
    } else {
      const double h = !up && down ? -step : step;
      a(k) += h;
      J.col(k) = (f(a) - fx) / h;
    }
  }
  return J;
}

LeastSquaresFit solve_least_squares(const LeastSquaresProblem& p) {
  const Eigen::Index n = p.x0.size();
  if (n == 0) throw ConfigError("/parameters", "at least one parameter to fit is required");
  if (p.lower.size() != n || p.upper.size() != n || !(p.lower.array() <= p.upper.array()).all())
    throw ConfigError("/parameters", "inconsistent bounds");
  Functor fn;
  fn.p = &p;
  LeastSquaresFit fit;
  const Vec x0 = clamp(p.x0, p.lower, p.upper);
  fit.r0 = p.residuals(x0);
  fn.m = fit.r0.size();
  if (fn.m == 0) throw ConfigError("/measurements", "at least one measurement is required");
  fn.rows = std::max(fn.m, n);
  Eigen::LevenbergMarquardt<Functor> lm(fn);
  lm.parameters.ftol = 1e-10;
  lm.parameters.xtol = 1e-9;
  lm.parameters.maxfev = p.max_evaluations;
  Vec x = x0;
  const auto info = lm.minimize(x);
  fit.x = clamp(x, p.lower, p.upper);
  fit.r = fn.eval(fit.x);
  fit.J = jacobian([&fn](const Vec& y) { return fn.eval(y); }, fit.x, fit.r, p.lower, p.upper, p.statistics_step, true);
  fit.iterations = static_cast<int>(lm.iter);
  fit.evaluations = fn.evaluations + 1;  // + the residuals at x0
  switch (info) {
    case Eigen::LevenbergMarquardtSpace::RelativeReductionTooSmall:
    case Eigen::LevenbergMarquardtSpace::RelativeErrorTooSmall:
    case Eigen::LevenbergMarquardtSpace::RelativeErrorAndReductionTooSmall:
    case Eigen::LevenbergMarquardtSpace::CosinusTooSmall:
    case Eigen::LevenbergMarquardtSpace::FtolTooSmall:
    case Eigen::LevenbergMarquardtSpace::XtolTooSmall:
    case Eigen::LevenbergMarquardtSpace::GtolTooSmall: fit.status = "converged"; break;
    case Eigen::LevenbergMarquardtSpace::TooManyFunctionEvaluation: fit.status = "evaluation limit reached"; break;
    default: fit.status = "stopped (MINPACK info " + std::to_string(static_cast<int>(info)) + ")";
  }
  return fit;
}

const char* to_string(VarianceSource v) {
  switch (v) {
    case VarianceSource::kResiduals: return "residuals";
    case VarianceSource::kStatedSigmas: return "stated sigmas";
    case VarianceSource::kNone: break;
  }
  return "none";
}

double student_t975(int dof) {
  static const double table[30] = {12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
                                   2.201,  2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
                                   2.080,  2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
  if (dof < 1) throw ConfigError("/dof", "must be >= 1");
  if (dof <= 30) return table[dof - 1];
  // Beyond the table: t(dof) is close to linear in 1/dof (30, 40, 60, 120, inf).
  static const double inv[5] = {1.0 / 30, 1.0 / 40, 1.0 / 60, 1.0 / 120, 0.0};
  static const double t[5] = {2.042, 2.021, 2.000, 1.980, 1.95996};
  const double u = 1.0 / dof;
  for (int k = 0; k < 4; ++k)
    if (u >= inv[k + 1]) return t[k + 1] + (t[k] - t[k + 1]) * (u - inv[k + 1]) / (inv[k] - inv[k + 1]);
  return t[4];
}

FitStatistics analyse_fit(const Mat& J, const Vec& r, bool sigmas_stated, double threshold) {
  FitStatistics s;
  const Eigen::Index m = J.rows(), n = J.cols();
  s.threshold = threshold;
  s.dof = static_cast<int>(m - n);
  Eigen::JacobiSVD<Mat> svd(J, Eigen::ComputeFullV);
  s.directions = svd.matrixV();
  s.singular_values = Vec::Zero(n);
  const Vec& sv = svd.singularValues();
  const double smax = sv.size() ? sv(0) : 0.0;
  for (Eigen::Index j = 0; j < sv.size(); ++j) s.singular_values(j) = smax > 0 ? sv(j) / smax : 0.0;
  std::vector<int> kept;
  for (Eigen::Index j = 0; j < n; ++j) {
    if (s.singular_values(j) < threshold || !(smax > 0))
      s.undetermined_directions.push_back(static_cast<int>(j));
    else
      kept.push_back(static_cast<int>(j));
  }
  s.determined.assign(static_cast<size_t>(n), true);
  for (Eigen::Index k = 0; k < n; ++k) {
    double null_part = 0;
    for (int j : s.undetermined_directions) null_part += s.directions(k, j) * s.directions(k, j);
    if (null_part > 1e-6) s.determined[static_cast<size_t>(k)] = false;
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  s.covariance = Mat::Constant(n, n, nan);
  s.correlation = Mat::Constant(n, n, nan);
  if (m > n) {
    s.variance = VarianceSource::kResiduals;
    s.variance_factor = r.squaredNorm() / static_cast<double>(m - n);
    s.quantile95 = student_t975(s.dof);
  } else if (sigmas_stated) {
    s.variance = VarianceSource::kStatedSigmas;
  } else {
    return s;
  }
  Mat cov = Mat::Zero(n, n);
  for (int j : kept) {
    const double sj = sv(j);
    cov += s.directions.col(j) * s.directions.col(j).transpose() / (sj * sj);
  }
  cov *= s.variance_factor;
  for (Eigen::Index a = 0; a < n; ++a)
    for (Eigen::Index b = 0; b < n; ++b) {
      if (!s.determined[static_cast<size_t>(a)] || !s.determined[static_cast<size_t>(b)]) continue;
      s.covariance(a, b) = cov(a, b);
      s.correlation(a, b) = cov(a, b) / std::sqrt(cov(a, a) * cov(b, b));
    }
  return s;
}

}  // namespace amb::calibration
