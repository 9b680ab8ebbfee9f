#include "numerics/calibration/calibration.hpp"

#include <algorithm>
#include <cmath>

#include "numerics/calibration/least_squares.hpp"
#include "numerics/calibration/predict.hpp"
#include "numerics/model/updating.hpp"
#include "rt/core/error.hpp"

namespace amb::calibration {

namespace {

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

bool is_position(const std::string& path) { return ends_with(path, "position_m") || ends_with(path, "start_m"); }

// Internal coordinates: the bounds of every parameter span 1 (header).
struct Coordinates {
  std::vector<double> p0, lo, hi;
  std::vector<bool> log;

  [[nodiscard]] double value(size_t k, double x) const {
    return log[k] ? p0[k] * std::exp(x * std::log(hi[k] / lo[k])) : p0[k] + x * (hi[k] - lo[k]);
  }
  [[nodiscard]] double coordinate(size_t k, double p) const {
    return log[k] ? std::log(p / p0[k]) / std::log(hi[k] / lo[k]) : (p - p0[k]) / (hi[k] - lo[k]);
  }
};

Coordinates coordinates(const model::RotorDescription& rotor, const std::vector<Parameter>& params) {
  if (params.empty()) throw ConfigError("/parameters", "at least one parameter to fit is required");
  Coordinates c;
  model::RotorDescription probe = rotor;
  for (size_t k = 0; k < params.size(); ++k) {
    const std::string f = "/parameters/" + std::to_string(k);
    const auto& p = params[k];
    for (size_t j = 0; j < k; ++j)
      if (params[j].path == p.path) throw ConfigError(f + "/path", "'" + p.path + "' is already fitted");
    const double v = model::parameter_ref(probe, p.path, f + "/path");
    if (p.lower.has_value() != p.upper.has_value()) throw ConfigError(f, "give both bounds or neither");
    const bool positive = !is_position(p.path) && (!p.lower || *p.lower > 0);
    const bool log = p.scale == Scale::kLog || (p.scale == Scale::kAuto && positive);
    double lo = p.lower.value_or(v / 2), hi = p.upper.value_or(v * 2);
    if (!p.lower && (!log || !(v > 0)))
      throw ConfigError(f, "bounds (lower, upper) are required for a parameter fitted on a linear scale");
    if (log && !(lo > 0)) throw ConfigError(f + "/lower", "a log-scaled parameter needs lower > 0");
    if (!(hi > lo && v >= lo && v <= hi)) throw ConfigError(f, "bounds must satisfy lower <= initial <= upper, lower < upper");
    c.p0.push_back(v);
    c.lo.push_back(lo);
    c.hi.push_back(hi);
    c.log.push_back(log);
  }
  return c;
}

double weight_of(const Measurement& m) {
  return m.sigma ? std::abs(measured_value(m)) / *m.sigma : m.weight;
}

void check_measurements(const std::vector<Measurement>& ms, const Options& o) {
  if (ms.empty()) throw ConfigError("/measurements", "at least one measurement is required");
  for (const auto& m : ms) {
    if (!(m.weight > 0) || !std::isfinite(m.weight)) throw ConfigError(m.field + "/weight", "must be > 0");
    if (m.sigma && (!(*m.sigma > 0) || !std::isfinite(*m.sigma))) throw ConfigError(m.field + "/sigma", "must be > 0");
    if (!(std::abs(measured_value(m)) > 0) || !std::isfinite(std::abs(measured_value(m))))
      throw ConfigError(m.field, "the measured value must be finite and non-zero");
    if (const auto* f = std::get_if<NaturalFrequency>(&m.what); f && f->mode < 1)
      throw ConfigError(m.field + "/mode", "must be >= 1");
    if (const auto* c = std::get_if<CriticalSpeed>(&m.what)) {
      if (c->index < 1) throw ConfigError(m.field + "/index", "must be >= 1");
      if (c->whirl != model::Whirl::kForward && c->whirl != model::Whirl::kBackward)
        throw ConfigError(m.field + "/whirl", "forward or backward");
      if (o.campbell_max_rpm > 0 && c->speed_rpm >= o.campbell_max_rpm)
        throw ConfigError(m.field + "/speed_rpm", "is above the Campbell sweep's top speed");
    }
    if (const auto* g = std::get_if<FrfEntry>(&m.what); g && (!(g->freq_hz > 0) || g->speed_rpm < 0))
      throw ConfigError(m.field + "/freq_hz", "needs freq_hz > 0 and speed_rpm >= 0");
    if (const auto* a = std::get_if<AmplitudeRatio>(&m.what); a && !(a->speed_rpm > 0))
      throw ConfigError(m.field + "/speed_rpm", "must be > 0");
  }
  if (!(o.campbell_step_rpm > 0)) throw ConfigError("/calibration/campbell_step_rpm", "must be > 0");
  if (!(o.undetermined_threshold > 0 && o.undetermined_threshold < 1))
    throw ConfigError("/calibration/undetermined_threshold", "must be in (0, 1)");
}

// Weighted relative residuals (header); an unavailable prediction counts as 0.
Vec residuals(const std::vector<Prediction>& pred, const std::vector<Measurement>& ms) {
  std::vector<double> r;
  for (size_t j = 0; j < ms.size(); ++j) {
    const double w = weight_of(ms[j]);
    const cdouble meas = measured_value(ms[j]);
    if (std::holds_alternative<FrfEntry>(ms[j].what)) {
      const bool ok = pred[j].available && std::abs(pred[j].value) > 0;
      const cdouble e = ok ? std::log(pred[j].value / meas) : cdouble(-1.0, 0.0);
      r.push_back(w * e.real());
      r.push_back(w * e.imag());
    } else {
      r.push_back(w * ((pred[j].available ? pred[j].value.real() : 0.0) / meas.real() - 1.0));
    }
  }
  return Eigen::Map<Vec>(r.data(), static_cast<Eigen::Index>(r.size()));
}

const char* kind_name(const Measurement& m) {
  static const char* names[] = {"natural_frequency", "critical_speed", "frf", "amplitude_ratio"};
  return names[m.what.index()];
}

std::vector<PredictionRow> prediction_rows(const std::vector<Measurement>& ms, const std::vector<Prediction>& p0,
                                           const std::vector<Prediction>& p1) {
  std::vector<PredictionRow> rows;
  const auto deg = [](cdouble v) { return std::arg(v) * 180.0 / kPi; };
  for (size_t j = 0; j < ms.size(); ++j) {
    PredictionRow row;
    row.kind = kind_name(ms[j]);
    row.field = ms[j].field;
    row.weight = weight_of(ms[j]);
    row.available = p1[j].available;
    const cdouble meas = measured_value(ms[j]);
    const bool frf = std::holds_alternative<FrfEntry>(ms[j].what);
    row.measured = frf ? std::abs(meas) : meas.real();
    row.initial = frf ? std::abs(p0[j].value) : p0[j].value.real();
    row.fitted = frf ? std::abs(p1[j].value) : p1[j].value.real();
    if (frf) {
      row.measured_phase_deg = deg(meas);
      row.initial_phase_deg = deg(p0[j].value);
      row.fitted_phase_deg = deg(p1[j].value);
    }
    rows.push_back(row);
  }
  return rows;
}

// Per parameter: value, bounds, and -- when determined -- sigma and the 95 % interval.
void estimates(const Coordinates& c, const std::vector<Parameter>& params, const LeastSquaresFit& fit,
               const FitStatistics& st, bool sigmas, Result& res) {
  for (size_t k = 0; k < params.size(); ++k) {
    const auto kk = static_cast<Eigen::Index>(k);
    ParameterEstimate e;
    e.path = params[k].path;
    e.initial = c.p0[k];
    e.value = c.value(k, fit.x(kk));
    e.lower = c.lo[k];
    e.upper = c.hi[k];
    e.log_scale = c.log[k];
    const double xlo = c.coordinate(k, c.lo[k]), xhi = c.coordinate(k, c.hi[k]);
    e.at_bound = std::abs(fit.x(kk) - xlo) < 1e-9 || std::abs(fit.x(kk) - xhi) < 1e-9;
    e.determined = st.determined[k];
    if (!e.determined) e.note = "undetermined: in a direction the data do not constrain (see undetermined)";
    const double var = st.covariance(kk, kk);
    if (e.determined && std::isfinite(var)) {
      const double sx = std::sqrt(std::max(0.0, var));
      const double q = st.quantile95 * sx;
      if (2 * q > 1.0) {  // the interval is wider than the bounds (they span 1 in x)
        e.determined = false;
        e.note = "undetermined: the 95 % interval is wider than the bounds";
      } else if (c.log[k]) {
        const double span = std::log(c.hi[k] / c.lo[k]);
        e.std_error = e.value * sx * span;
        e.ci95_low = e.value * std::exp(-q * span);
        e.ci95_high = e.value * std::exp(q * span);
      } else {
        const double span = c.hi[k] - c.lo[k];
        e.std_error = sx * span;
        e.ci95_low = e.value - q * span;
        e.ci95_high = e.value + q * span;
      }
    }
    if (e.std_error && sigmas && st.variance == VarianceSource::kResiduals && st.variance_factor > 0)
      e.std_error_stated = *e.std_error / std::sqrt(st.variance_factor);
    if (e.at_bound && e.determined) e.note = "at a bound: the interval assumes the bound is not active";
    res.parameters.push_back(e);
  }
  res.correlation = st.correlation;
  for (size_t k = 0; k < params.size(); ++k)
    if (!res.parameters[k].determined) {
      res.correlation.row(static_cast<Eigen::Index>(k)).setConstant(std::nan(""));
      res.correlation.col(static_cast<Eigen::Index>(k)).setConstant(std::nan(""));
    }
}

}  // namespace

Result calibrate(const model::RotorDescription& rotor, const std::vector<Parameter>& params,
                 const std::vector<Measurement>& ms, const Options& o) {
  const Coordinates c = coordinates(rotor, params);
  check_measurements(ms, o);
  model::validate(rotor);
  const auto apply = [&](const Vec& x) {
    model::RotorDescription r = rotor;
    for (size_t k = 0; k < params.size(); ++k)
      model::parameter_ref(r, params[k].path) = c.value(k, x(static_cast<Eigen::Index>(k)));
    return r;
  };
  const Eigen::Index n = static_cast<Eigen::Index>(params.size());
  const auto p0 = predict(rotor, ms, o);
  for (size_t j = 0; j < ms.size(); ++j)
    if (!p0[j].available)
      throw ConfigError(ms[j].field, std::string("the model cannot predict this ") + kind_name(ms[j]) +
                                         " at the initial parameters (no such mode or critical speed in the sweep)");
  LeastSquaresProblem lsq;
  lsq.residuals = [&](const Vec& x) { return residuals(predict(apply(x), ms, o), ms); };
  lsq.x0 = Vec::Zero(n);
  lsq.lower.resize(n);
  lsq.upper.resize(n);
  for (size_t k = 0; k < params.size(); ++k) {
    lsq.lower(static_cast<Eigen::Index>(k)) = c.coordinate(k, c.lo[k]);
    lsq.upper(static_cast<Eigen::Index>(k)) = c.coordinate(k, c.hi[k]);
  }
  lsq.max_evaluations = o.max_evaluations;
  const LeastSquaresFit fit = solve_least_squares(lsq);
  const bool sigmas = std::all_of(ms.begin(), ms.end(), [](const Measurement& m) { return m.sigma.has_value(); });
  const FitStatistics st = analyse_fit(fit.J, fit.r, sigmas, o.undetermined_threshold);

  Result res;
  res.updated = apply(fit.x);
  estimates(c, params, fit, st, sigmas, res);
  res.predictions = prediction_rows(ms, p0, predict(res.updated, ms, o));
  res.singular_values = st.singular_values;
  for (int j : st.undetermined_directions) {
    UndeterminedCombination u;
    u.singular_value = st.singular_values(j);
    for (Eigen::Index k = 0; k < n; ++k) u.components.push_back(st.directions(k, j));
    res.undetermined.push_back(u);
  }
  res.residuals = static_cast<int>(fit.r.size());
  res.dof = st.dof;
  res.iterations = fit.iterations;
  res.evaluations = fit.evaluations + 2;
  res.variance_factor = st.variance_factor;
  res.variance_source = to_string(st.variance);
  res.quantile95 = st.quantile95;
  res.threshold = st.threshold;
  res.solver_status = fit.status;
  res.initial_cost = 0.5 * fit.r0.squaredNorm();
  res.final_cost = 0.5 * fit.r.squaredNorm();
  return res;
}

}  // namespace amb::calibration
