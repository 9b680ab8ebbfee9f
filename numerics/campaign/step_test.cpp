#include "numerics/campaign/step_test.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <unsupported/Eigen/FFT>

#include "rt/core/error.hpp"
#include "numerics/model/fem.hpp"

namespace amb::campaign {

void validate(const StepTestConfig& c) {
  if (!std::isfinite(c.force_n) || c.force_n == 0) throw ConfigError("/force_n", "must be finite and non-zero");
  if (c.channel < 0 || c.channel > 3) throw ConfigError("/channel", "must be 0..3 (A x, A y, B x, B y)");
  if (!(c.t_on_s >= 0)) throw ConfigError("/t_on_s", "must be >= 0");
  if (!(c.duration_s > c.t_on_s + c.plateau_to_s)) throw ConfigError("/duration_s", "must cover the step and the plateau window");
  if (!(c.plateau_to_s > c.plateau_from_s && c.plateau_from_s >= 0)) throw ConfigError("/plateau_from_s", "window must be ascending");
  if (!(c.band_fraction > 0 && c.band_fraction < 0.5)) throw ConfigError("/band_fraction", "must be in (0, 0.5)");
  for (size_t i = 0; i < c.resonance_hz.size(); ++i)
    if (!(c.resonance_hz[i] > 0)) throw ConfigError("/resonance_hz/" + std::to_string(i), "must be > 0");
  if (c.trace_points < 2) throw ConfigError("/trace_points", "must be >= 2");
}

StepTestResult run_step_test(const SimRig& rig_in, const StepTestConfig& c) {
  validate(c);
  SimRig rig = rig_in;
  const model::FemModel fem = model::assemble(rig.backend.rotor);
  const auto bearing = static_cast<size_t>(c.channel / 2);
  if (bearing >= fem.amb_actuator_nodes.size()) throw ConfigError("/channel", "the rotor has no such bearing");
  plant::ForceDisturbance d;
  d.kind = plant::ForceDisturbance::Kind::kStep;
  d.node = fem.amb_actuator_nodes[bearing];
  d.axis = c.channel % 2 == 0 ? plant::Axis::kX : plant::Axis::kY;
  d.amplitude_n = c.force_n;
  d.t_on_s = c.t_on_s;
  rig.backend.plant.disturbances.push_back(d);
  RigSession s(rig);
  const double ts = s.ts_s();
  std::vector<double> t, y;
  const auto n = static_cast<std::int64_t>(std::llround(c.duration_s / ts));
  t.reserve(static_cast<size_t>(n));
  y.reserve(static_cast<size_t>(n));
  s.run(n, [&](const loop::TelemetryFrame& f) {
    t.push_back(f.t_s);
    y.push_back(f.displacement_m[static_cast<size_t>(c.channel)]);
  });
  StepTestResult r;
  const auto on = static_cast<size_t>(std::lround(c.t_on_s / ts));
  const size_t len = y.size() - on;
  double y_end = 0;
  const size_t tail = std::max<size_t>(1, len / 10);
  for (size_t i = y.size() - tail; i < y.size(); ++i) y_end += y[i];
  y_end /= static_cast<double>(tail);
  for (size_t i = on; i < y.size(); ++i)
    if (std::abs(y[i]) > std::abs(r.peak_m)) {
      r.peak_m = y[i];
      r.peak_time_s = t[i] - c.t_on_s;
    }
  for (size_t i = y.size(); i-- > on;)
    if (std::abs(y[i] - y_end) > 0.02 * std::abs(r.peak_m)) {
      r.settling_time_s = t[i] - c.t_on_s;
      break;
    }
  double pl = 0;
  int np = 0;
  for (size_t i = on; i < y.size(); ++i) {
    const double dt = t[i] - c.t_on_s;
    if (dt >= c.plateau_from_s && dt <= c.plateau_to_s) {
      pl += y[i];
      ++np;
    }
  }
  r.plateau_m = np > 0 ? pl / np : 0.0;
  r.stiffness_n_m = r.plateau_m != 0 ? std::abs(c.force_n / r.plateau_m) : 0.0;
  // Band energies of the response after the step.
  std::vector<double> seg(y.begin() + static_cast<std::ptrdiff_t>(on), y.end());
  for (double& v : seg) v -= y_end;
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> spec;
  fft.fwd(spec, seg);
  const double df = 1.0 / (static_cast<double>(seg.size()) * ts);
  for (double fr : c.resonance_hz) {
    double e = 0;
    for (size_t k = 1; k < seg.size() / 2; ++k) {
      const double f = static_cast<double>(k) * df;
      if (std::abs(f - fr) <= c.band_fraction * fr) e += std::norm(spec[k]);
    }
    r.band_energy_m2s.push_back(2 * ts / static_cast<double>(seg.size()) * e);
  }
  // Decimated trace: per bucket the sample of largest magnitude.
  const size_t buckets = std::min<size_t>(static_cast<size_t>(c.trace_points), y.size());
  for (size_t b = 0; b < buckets; ++b) {
    const size_t i0 = b * y.size() / buckets, i1 = (b + 1) * y.size() / buckets;
    size_t best = i0;
    for (size_t i = i0; i < i1; ++i)
      if (std::abs(y[i]) > std::abs(y[best])) best = i;
    r.trace_t_s.push_back(t[best]);
    r.trace_y_m.push_back(y[best]);
  }
  return r;
}

}  // namespace amb::campaign
