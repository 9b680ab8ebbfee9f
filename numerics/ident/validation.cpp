#include "numerics/ident/validation.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <unsupported/Eigen/NonLinearOptimization>
#include <unsupported/Eigen/NumericalDiff>

#include "rt/core/error.hpp"

namespace amb::ident {

namespace {

struct Residuals {
  using Scalar = double;
  using InputType = Eigen::VectorXd;
  using ValueType = Eigen::VectorXd;
  using JacobianType = Eigen::MatrixXd;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };

  const FrfData* measured = nullptr;
  const std::vector<FitParameter>* params = nullptr;
  const FrfModel* model = nullptr;
  std::vector<size_t> freq_index;            // fitted frequencies
  std::vector<double> freqs;
  std::vector<std::vector<double>> weight;   // [point][pair] 0 = dropped
  Pairs pairs;
  int m = 0;
  std::shared_ptr<int> evaluations = std::make_shared<int>(0);  // shared by the copies NumericalDiff makes

  int inputs() const { return static_cast<int>(params->size()); }
  int values() const { return m; }

  std::vector<double> values_at(const Eigen::VectorXd& x) const {
    std::vector<double> v(params->size());
    for (size_t i = 0; i < v.size(); ++i) {
      const auto& p = (*params)[i];
      v[i] = std::clamp(p.initial + p.scale * x[static_cast<Eigen::Index>(i)], p.lower, p.upper);
    }
    return v;
  }

  int operator()(const Eigen::VectorXd& x, Eigen::VectorXd& r) const {
    ++*evaluations;
    std::vector<CMat> g;
    try {
      g = (*model)(values_at(x), freqs);
    } catch (const std::exception&) {
      r.setConstant(m, 1e3);  // outside the model's domain: a large, flat cost
      return 0;
    }
    fill(g, r);
    return 0;
  }

  void fill(const std::vector<CMat>& g, Eigen::VectorXd& r) const {
    r.resize(m);
    int k = 0;
    for (size_t p = 0; p < freq_index.size(); ++p)
      for (size_t q = 0; q < pairs.size(); ++q) {
        const auto [i, j] = pairs[q];
        const double w = weight[p][q];
        if (w == 0) {
          r[k++] = 0;
          r[k++] = 0;
          continue;
        }
        const cdouble lr = std::log(g[p](i, j) / measured->G[freq_index[p]](i, j));
        r[k++] = w * lr.real();
        r[k++] = w * lr.imag();
      }
  }
};

}  // namespace

FitResult fit_frf(const FrfData& meas, const std::vector<FitParameter>& params, const FrfModel& model,
                  const FitOptions& opt) {
  if (meas.G.empty() || meas.G.size() != meas.frequencies_hz.size())
    throw ConfigError("/measured", "needs one G per frequency");
  if (opt.pairs.empty()) throw ConfigError("/pairs", "at least one input/output pair");
  if (params.empty()) throw ConfigError("/parameters", "at least one parameter");
  for (size_t i = 0; i < params.size(); ++i)
    if (!(params[i].scale > 0)) throw ConfigError("/parameters/" + std::to_string(i) + "/scale", "must be > 0");
  for (const auto& [i, j] : opt.pairs)
    if (i < 0 || j < 0 || i >= meas.G.front().rows() || j >= meas.G.front().cols())
      throw ConfigError("/pairs", "pair outside the FRF matrix");

  Residuals res;
  res.measured = &meas;
  res.params = &params;
  res.model = &model;
  res.pairs = opt.pairs;
  for (size_t k = 0; k < meas.G.size(); ++k) {
    std::vector<double> w(opt.pairs.size(), 0.0);
    bool any = false;
    for (size_t q = 0; q < opt.pairs.size(); ++q) {
      const auto [i, j] = opt.pairs[q];
      const cdouble g = meas.G[k](i, j);
      if (!(std::abs(g) > 0) || !std::isfinite(std::abs(g))) continue;
      if (!meas.coherence.empty() && meas.coherence[k](i, j) < opt.min_coherence) continue;
      double rel = opt.min_relative_error;
      if (!meas.std_error.empty()) rel = std::max(rel, meas.std_error[k](i, j) / std::abs(g));
      w[q] = 1.0 / rel;
      any = true;
    }
    if (!any) continue;
    res.freq_index.push_back(k);
    res.freqs.push_back(meas.frequencies_hz[k]);
    res.weight.push_back(std::move(w));
  }
  res.m = static_cast<int>(2 * res.freq_index.size() * opt.pairs.size());
  if (res.m < static_cast<int>(params.size()))
    throw ConfigError("/measured", "too few usable points (coherence) for the parameters fitted");

  FitResult out;
  for (const auto& p : params) {
    out.names.push_back(p.name);
    out.initial.push_back(p.initial);
  }
  const Eigen::Index n = static_cast<Eigen::Index>(params.size());
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  std::vector<double> init_values = res.values_at(x);
  std::vector<CMat> g0;
  try {
    g0 = model(init_values, meas.frequencies_hz);
  } catch (const std::exception& e) {
    throw NumericError(std::string("fit_frf: the model fails at the initial parameters: ") + e.what());
  }
  std::vector<CMat> g0_fit;
  std::vector<CMat> meas_fit;
  for (size_t k : res.freq_index) {
    g0_fit.push_back(g0[k]);
    meas_fit.push_back(meas.G[k]);
  }
  Eigen::VectorXd r0;
  res.fill(g0_fit, r0);
  out.cost_before = r0.squaredNorm();

  Eigen::NumericalDiff<Residuals> numdiff(res, 1e-6);
  Eigen::LevenbergMarquardt<Eigen::NumericalDiff<Residuals>> lm(numdiff);
  lm.parameters.maxfev = opt.max_evaluations;
  lm.parameters.xtol = 1e-10;
  lm.parameters.ftol = 1e-12;
  const auto status = lm.minimize(x);
  out.solver_status = std::to_string(static_cast<int>(status));
  switch (status) {
    case Eigen::LevenbergMarquardtSpace::RelativeReductionTooSmall: out.solver_status = "converged (cost)"; break;
    case Eigen::LevenbergMarquardtSpace::RelativeErrorTooSmall: out.solver_status = "converged (step)"; break;
    case Eigen::LevenbergMarquardtSpace::RelativeErrorAndReductionTooSmall: out.solver_status = "converged"; break;
    case Eigen::LevenbergMarquardtSpace::CosinusTooSmall: out.solver_status = "converged (gradient)"; break;
    case Eigen::LevenbergMarquardtSpace::TooManyFunctionEvaluation: out.solver_status = "stopped: evaluation limit"; break;
    default: break;
  }

  out.fitted = res.values_at(x);
  Eigen::VectorXd r1;
  res(x, r1);
  out.cost_after = r1.squaredNorm();
  // Covariance in physical units from the Jacobian at the optimum.
  Eigen::MatrixXd J(res.m, n);
  numdiff.df(x, J);
  int used = 0;
  for (const auto& w : res.weight)
    for (double v : w) used += v > 0 ? 2 : 0;
  out.residuals = used;
  const double dof = std::max(1, used - static_cast<int>(n));
  const double s2 = out.cost_after / dof;
  Eigen::MatrixXd JtJ = J.transpose() * J;
  Eigen::MatrixXd cov_x = JtJ.completeOrthogonalDecomposition().pseudoInverse() * s2;
  out.covariance = Mat(n, n);
  out.ci95.resize(params.size());
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j)
      out.covariance(i, j) = cov_x(i, j) * params[static_cast<size_t>(i)].scale * params[static_cast<size_t>(j)].scale;
    out.ci95[static_cast<size_t>(i)] = 1.96 * std::sqrt(std::max(0.0, out.covariance(i, i)));
  }
  out.evaluations = *res.evaluations;
  out.initial_frf = g0;
  out.fitted_frf = model(out.fitted, meas.frequencies_hz);
  std::vector<CMat> g1_fit;
  for (size_t k : res.freq_index) g1_fit.push_back(out.fitted_frf[k]);
  // Plain RMS over the points the fit used (coherent enough), unweighted.
  std::vector<std::vector<double>> used_mask = res.weight;
  for (auto& w : used_mask)
    for (double& v : w) v = v > 0 ? 1.0 : 0.0;
  out.error_before = frf_error(g0_fit, meas_fit, opt.pairs, used_mask);
  out.error_after = frf_error(g1_fit, meas_fit, opt.pairs, used_mask);
  out.weighted_before = frf_error(g0_fit, meas_fit, opt.pairs, res.weight);
  out.weighted_after = frf_error(g1_fit, meas_fit, opt.pairs, res.weight);
  return out;
}

}  // namespace amb::ident
