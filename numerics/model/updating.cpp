#include "numerics/model/updating.hpp"

#include <algorithm>
#include <cmath>
#include <unsupported/Eigen/NonLinearOptimization>
#include <unsupported/Eigen/NumericalDiff>

#include "rt/core/error.hpp"

namespace amb::model {

namespace {

std::vector<std::string> split(const std::string& path) {
  std::vector<std::string> parts;
  size_t i = 0;
  if (path.empty() || path[0] != '/') return parts;
  while (i < path.size()) {
    const size_t j = path.find('/', i + 1);
    parts.push_back(path.substr(i + 1, j == std::string::npos ? std::string::npos : j - i - 1));
    if (j == std::string::npos) break;
    i = j;
  }
  return parts;
}

template <class T>
T& element(std::vector<T>& v, const std::string& s, const std::string& field) {
  size_t k = 0;
  try {
    size_t used = 0;
    k = std::stoul(s, &used);
    if (used != s.size()) throw std::invalid_argument(s);
  } catch (const std::exception&) {
    throw ConfigError(field, "'" + s + "' is not an index");
  }
  if (k >= v.size()) throw ConfigError(field, "index " + s + " is out of range");
  return v[k];
}

double& opt(std::optional<double>& o, const std::string& field) {
  if (!o) throw ConfigError(field, "the parameter is not set in the description");
  return *o;
}

}  // namespace

double& parameter_ref(RotorDescription& r, const std::string& path, const std::string& field) {
  const auto p = split(path);
  const auto bad = [&]() -> double& { throw ConfigError(field, "unknown or unsupported parameter '" + path + "'"); };
  if (p.size() == 3) {
    const std::string& list = p[0];
    const std::string& name = p[2];
    if (list == "sleeves") {
      auto& s = element(r.sleeves, p[1], field);
      if (name == "effective_diameter_m") return s.effective_diameter_m;
      if (name == "outer_diameter_m") return s.outer_diameter_m;
      if (name == "length_m") return s.length_m;
      if (name == "start_m") return s.start_m;
    } else if (list == "disks") {
      auto& d = element(r.disks, p[1], field);
      if (name == "position_m") return d.position_m;
      if (name == "mass_kg") return opt(d.mass_kg, field);
      if (name == "polar_inertia_kg_m2") return opt(d.polar_inertia_kg_m2, field);
      if (name == "diametral_inertia_kg_m2") return opt(d.diametral_inertia_kg_m2, field);
      if (name == "thickness_m") return opt(d.thickness_m, field);
      if (name == "outer_diameter_m") return opt(d.outer_diameter_m, field);
    } else if (list == "materials") {
      auto& m = element(r.materials, p[1], field);
      if (name == "youngs_modulus_pa") return m.youngs_modulus_pa;
      if (name == "density_kg_m3") return m.density_kg_m3;
    } else if (list == "sections") {
      auto& s = element(r.sections, p[1], field);
      if (name == "outer_diameter_m") return s.outer_diameter_m;
    } else if (list == "point_masses") {
      auto& s = element(r.point_masses, p[1], field);
      if (name == "mass_kg") return s.mass_kg;
      if (name == "position_m") return s.position_m;
    } else if (list == "ambs") {
      auto& a = element(r.ambs, p[1], field);
      if (name == "kx_n_m") return opt(a.kx_n_m, field);
      if (name == "ki_n_a") return opt(a.ki_n_a, field);
      if (name == "sensor_position_m") return a.sensor_position_m;
      if (name == "actuator_position_m") return a.actuator_position_m;
    } else if (list == "bearings") {
      auto& b = element(r.bearings, p[1], field);
      if (name == "kxx") return b.kxx;
      if (name == "kyy") return b.kyy;
    }
  } else if (p.size() == 2 && p[0] == "coupling" && r.coupling) {
    if (p[1] == "k_translational_n_m") return r.coupling->k_translational_n_m;
    if (p[1] == "k_rotational_nm_rad") return r.coupling->k_rotational_nm_rad;
  }
  return bad();
}

std::vector<double> bending_frequencies_hz(const FemModel& m, Boundary b, int count) {
  const auto pm = planar_modes(m, b);
  const int skip = b == Boundary::kFreeFree ? 2 : 0;
  std::vector<double> f;
  for (Eigen::Index j = skip; j < pm.omega_rad_s.size() && static_cast<int>(f.size()) < count; ++j)
    f.push_back(std::abs(pm.omega_rad_s(j)) / (2 * kPi));
  return f;
}

namespace {

struct Problem {
  using Scalar = double;
  using InputType = Eigen::VectorXd;
  using ValueType = Eigen::VectorXd;
  using JacobianType = Eigen::MatrixXd;
  enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };

  const RotorDescription* base;
  const std::vector<UpdateParameter>* params;
  const std::vector<MeasuredFrequency>* meas;
  std::vector<double> p0, lo, hi;
  Boundary boundary;
  int max_mode;

  int inputs() const { return static_cast<int>(params->size()); }
  int values() const { return static_cast<int>(meas->size()); }

  RotorDescription apply(const Vec& s) const {
    RotorDescription r = *base;
    for (size_t k = 0; k < params->size(); ++k)
      parameter_ref(r, (*params)[k].path) = std::clamp(p0[k] * std::exp(s(static_cast<Eigen::Index>(k))), lo[k], hi[k]);
    return r;
  }
  std::vector<double> freqs(const Vec& s) const {
    return bending_frequencies_hz(assemble(apply(s)), boundary, max_mode);
  }
  int operator()(const Vec& s, Vec& r) const {
    const auto f = freqs(s);
    for (size_t j = 0; j < meas->size(); ++j) {
      const auto& m = (*meas)[j];
      const double fm = static_cast<size_t>(m.mode) <= f.size() ? f[static_cast<size_t>(m.mode - 1)] : 0.0;
      r(static_cast<Eigen::Index>(j)) = m.weight * (fm / m.freq_hz - 1.0);
    }
    return 0;
  }
};

}  // namespace

UpdateResult update_model(const RotorDescription& rotor, const std::vector<UpdateParameter>& params,
                          const std::vector<MeasuredFrequency>& meas, Boundary b) {
  if (params.empty()) throw ConfigError("/parameters", "at least one parameter to fit is required");
  if (meas.empty()) throw ConfigError("/measured", "at least one measured frequency is required");
  int max_mode = 0;
  for (size_t j = 0; j < meas.size(); ++j) {
    const std::string f = "/measured/" + std::to_string(j);
    if (meas[j].mode < 1) throw ConfigError(f + "/mode", "must be >= 1");
    if (!(meas[j].freq_hz > 0)) throw ConfigError(f + "/freq_hz", "must be > 0");
    if (!(meas[j].weight > 0)) throw ConfigError(f + "/weight", "must be > 0");
    max_mode = std::max(max_mode, meas[j].mode);
  }
  Problem pr;
  pr.base = &rotor;
  pr.params = &params;
  pr.meas = &meas;
  pr.boundary = b;
  pr.max_mode = max_mode;
  RotorDescription probe = rotor;
  for (size_t k = 0; k < params.size(); ++k) {
    const std::string f = "/parameters/" + std::to_string(k);
    const double v = parameter_ref(probe, params[k].path, f + "/path");
    if (!(v > 0)) throw ConfigError(f + "/path", "the initial value must be > 0 to be fitted");
    double lo = params[k].lower, hi = params[k].upper;
    if (lo == 0 && hi == 0) {
      lo = v / 2;
      hi = v * 2;
    }
    if (!(lo > 0 && hi > lo && v >= lo && v <= hi))
      throw ConfigError(f, "bounds must satisfy 0 < lower <= initial <= upper");
    pr.p0.push_back(v);
    pr.lo.push_back(lo);
    pr.hi.push_back(hi);
  }
  validate(rotor);

  UpdateResult res;
  const Vec s0 = Vec::Zero(static_cast<Eigen::Index>(params.size()));
  const auto f0 = pr.freqs(s0);
  Vec r0(static_cast<Eigen::Index>(meas.size()));
  pr(s0, r0);
  res.initial_cost = 0.5 * r0.squaredNorm();

  Eigen::NumericalDiff<Problem> nd(pr, 1e-7);
  Eigen::LevenbergMarquardt<Eigen::NumericalDiff<Problem>> lm(nd);
  lm.parameters.ftol = 1e-12;
  lm.parameters.xtol = 1e-12;
  lm.parameters.maxfev = 400;
  Vec s = s0;
  lm.minimize(s);
  // Clamp into the bounds and report the clamped point.
  for (Eigen::Index k = 0; k < s.size(); ++k) {
    const size_t kk = static_cast<size_t>(k);
    s(k) = std::log(std::clamp(pr.p0[kk] * std::exp(s(k)), pr.lo[kk], pr.hi[kk]) / pr.p0[kk]);
  }
  res.iterations = static_cast<int>(lm.iter);
  res.updated = pr.apply(s);
  Vec r1(r0.size());
  pr(s, r1);
  res.final_cost = 0.5 * r1.squaredNorm();
  const auto f1 = pr.freqs(s);
  for (size_t k = 0; k < params.size(); ++k) {
    res.paths.push_back(params[k].path);
    res.initial_values.push_back(pr.p0[k]);
    res.values.push_back(parameter_ref(res.updated, params[k].path));
  }
  for (const auto& m : meas) {
    ModeResidual mr;
    mr.mode = m.mode;
    mr.measured_hz = m.freq_hz;
    const size_t j = static_cast<size_t>(m.mode - 1);
    mr.initial_hz = j < f0.size() ? f0[j] : 0.0;
    mr.updated_hz = j < f1.size() ? f1[j] : 0.0;
    mr.initial_error_pct = 100.0 * (mr.initial_hz / m.freq_hz - 1.0);
    mr.updated_error_pct = 100.0 * (mr.updated_hz / m.freq_hz - 1.0);
    res.modes.push_back(mr);
  }
  // Standard errors: cov(s) = sigma^2 (J'J)^-1, sigma^2 = SSR / (m - n);
  // dp = p ds in log space.
  const Eigen::Index mres = r0.size(), npar = s.size();
  if (mres > npar) {
    Mat J(mres, npar);
    nd.df(s, J);
    const double sigma2 = r1.squaredNorm() / static_cast<double>(mres - npar);
    const Mat JtJ = J.transpose() * J;
    Eigen::FullPivLU<Mat> lu(JtJ);
    if (lu.isInvertible()) {
      const Mat cov = sigma2 * lu.inverse();
      for (Eigen::Index k = 0; k < npar; ++k)
        res.std_errors.push_back(res.values[static_cast<size_t>(k)] * std::sqrt(std::max(0.0, cov(k, k))));
    }
  }
  return res;
}

}  // namespace amb::model
