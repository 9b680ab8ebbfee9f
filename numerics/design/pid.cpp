// Discrete PID realization; see pid.hpp for the difference equations.
#include "numerics/design/pid.hpp"

#include <cmath>

#include "rt/core/error.hpp"
#include "numerics/design/interconnect.hpp"

namespace amb::design {

namespace {
// Built with append, not operator+: GCC 12 emits a false -Wrestrict on
// std::string + const char* at -O2.
std::string field(const std::string& pre, const char* f) {
  std::string s;
  s.reserve(pre.size() + 32);
  s.append(pre);
  s.append(f);
  return s;
}
}  // namespace

void validate(const PidAxis& p, const std::string& pre) {
  auto finite = [&](double v, const char* f) {
    if (!std::isfinite(v)) throw ConfigError(field(pre, f), "must be finite");
  };
  finite(p.kp, "/kp");
  finite(p.ki, "/ki");
  finite(p.kd, "/kd");
  finite(p.derivative_cutoff_hz, "/derivative_cutoff_hz");
  finite(p.output_limit, "/output_limit");
  finite(p.ts_s, "/ts_s");
  if (p.ts_s <= 0) throw ConfigError(field(pre, "/ts_s"), "must be > 0");
  if (p.output_limit <= 0) throw ConfigError(field(pre, "/output_limit"), "must be > 0");
  if (p.derivative_cutoff_hz <= 0) throw ConfigError(field(pre, "/derivative_cutoff_hz"), "must be > 0");
  // The RT PID's limit (rt/control/pid.hpp), so that a design the rig would
  // refuse is refused here, where the request names the field: for Tustin a
  // positive filter pole, 2 tau > T, i.e. a cutoff below 1/(pi T) (3183 Hz at
  // 10 kHz; the Nyquist frequency is 5 kHz). Negative gains stay designable:
  // the checks show such a loop unstable (tests design one on purpose).
  if (p.derivative == DerivativeDiscretization::kTustin && p.derivative_cutoff_hz * kPi * p.ts_s >= 1.0) {
    throw ConfigError(field(pre, "/derivative_cutoff_hz"), "must be below 1/(pi ts) for the Tustin derivative filter");
  }
  if (p.filters.size() > static_cast<size_t>(control::kMaxFilters))
    throw ConfigError(field(pre, "/filters"), "at most " + std::to_string(control::kMaxFilters) + " filter sections");
  for (size_t j = 0; j < p.filters.size(); ++j)
    control::validate_filter(p.filters[j], p.ts_s, field(pre, "/filters/") + std::to_string(j));
}

DiscreteStateSpace filter_realization(const PidAxis& p) {
  validate(p);
  DiscreteStateSpace f;
  f.ts_s = p.ts_s;
  f.A = Mat::Zero(0, 0);
  f.B = Mat::Zero(0, 1);
  f.C = Mat::Zero(1, 0);
  f.D = Mat::Identity(1, 1);
  for (const auto& spec : p.filters) {
    // The RT section (rt/control/biquad.hpp) with states (s1, s2):
    // y = b0 x + s1, s1' = (b1 - a1 b0) x - a1 s1 + s2, s2' = (b2 - a2 b0) x - a2 s1.
    const control::Biquad b = control::make_biquad(spec, p.ts_s, "");
    DiscreteStateSpace s;
    s.ts_s = p.ts_s;
    s.A = Mat(2, 2);
    s.A << -b.a1, 1.0, -b.a2, 0.0;
    s.B = Mat(2, 1);
    s.B << b.b1 - b.a1 * b.b0, b.b2 - b.a2 * b.b0;
    s.C = Mat(1, 2);
    s.C << 1.0, 0.0;
    s.D = Mat::Constant(1, 1, b.b0);
    f = series(f, s);
  }
  return f;
}

DiscreteStateSpace pid_realization(const PidAxis& p) {
  validate(p);
  const double T = p.ts_s;
  const double wf = 2 * kPi * p.derivative_cutoff_hz;
  double alpha = 0, beta = 0;
  if (p.derivative == DerivativeDiscretization::kBackwardEuler) {
    alpha = 1.0 / (1.0 + T * wf);
    beta = wf / (1.0 + T * wf);
  } else {
    alpha = (2.0 - T * wf) / (2.0 + T * wf);
    beta = 2.0 * wf / (2.0 + T * wf);
  }
  const bool has_i = p.ki != 0, has_d = p.kd != 0;
  const Eigen::Index n = (has_i ? 1 : 0) + (has_d ? 1 : 0);
  DiscreteStateSpace s;
  s.ts_s = T;
  s.A = Mat::Zero(n, n);
  s.B = Mat::Zero(n, 1);
  s.C = Mat::Zero(1, n);
  s.D = Mat::Constant(1, 1, p.kp);
  Eigen::Index k = 0;
  if (has_i) {
    // xi[k] = I[k-1]; I[k] = xi + T e; xi[k+1] = xi + T e; u += ki (xi + T e)
    s.A(k, k) = 1.0;
    s.B(k, 0) = T;
    s.C(0, k) = p.ki;
    s.D(0, 0) += p.ki * T;
    ++k;
  }
  if (has_d) {
    // xd[k] = alpha d[k-1] - beta e[k-1]; d[k] = xd + beta e;
    // xd[k+1] = alpha d[k] - beta e[k] = alpha xd + beta (alpha - 1) e
    s.A(k, k) = alpha;
    s.B(k, 0) = beta * (alpha - 1.0);
    s.C(0, k) = p.kd;
    s.D(0, 0) += p.kd * beta;
    ++k;
  }
  return p.filters.empty() ? s : series(filter_realization(p), s);
}

DiscreteStateSpace pid_realization(const std::vector<PidAxis>& axes) {
  if (axes.empty()) throw ConfigError("", "no PID axes given");
  DiscreteStateSpace out;
  for (std::size_t i = 0; i < axes.size(); ++i) {
    std::string pre = std::to_string(i);
    pre.insert(pre.begin(), '/');
    validate(axes[i], pre);
    if (i > 0 && std::abs(axes[i].ts_s - axes[0].ts_s) > 1e-15) {
      throw ConfigError(field(pre, "/ts_s"), "all axes must share the sample time");
    }
    const auto s = pid_realization(axes[i]);
    out = i == 0 ? s : append(out, s);
  }
  return out;
}

}  // namespace amb::design
