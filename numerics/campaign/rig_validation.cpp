#include "numerics/campaign/rig_validation.hpp"

#include <cmath>

#include "rt/core/error.hpp"
#include "numerics/model/amb.hpp"

namespace amb::campaign {

RigModelParameters rig_parameters(const io::SimBackendConfig& c) {
  RigModelParameters p;
  for (const auto& a : c.rotor.ambs) {
    const auto lin = model::amb_gains(a);
    p.kx_n_m.push_back(lin.kx_n_m * c.chain.kx_scale);
    p.ki_n_a.push_back(lin.ki_n_a * c.chain.ki_scale);
  }
  p.delay_s = c.chain.delay_s;
  p.amplifier_bandwidth_hz = c.chain.amplifier_bandwidth_hz;
  return p;
}

io::SimBackendConfig with_parameters(const io::SimBackendConfig& c, const RigModelParameters& p) {
  if (p.kx_n_m.size() != c.rotor.ambs.size() || p.ki_n_a.size() != c.rotor.ambs.size())
    throw ConfigError("/parameters", "one kx and one ki per AMB");
  io::SimBackendConfig out = c;
  for (size_t b = 0; b < out.rotor.ambs.size(); ++b) {
    out.rotor.ambs[b].kx_n_m = p.kx_n_m[b];
    out.rotor.ambs[b].ki_n_a = p.ki_n_a[b];
  }
  out.chain.kx_scale = 1.0;
  out.chain.ki_scale = 1.0;
  out.chain.delay_s = p.delay_s;
  out.chain.amplifier_bandwidth_hz = p.amplifier_bandwidth_hz;
  return out;
}

std::vector<CMat> rig_model_frf(const io::SimBackendConfig& config, const std::vector<double>& f) {
  io::SimBackendConfig c = config;
  c.engine = io::SimBackendConfig::Engine::kLinear;
  // Standstill only: the smallest speed table.
  c.plant.max_speed_rpm = c.plant.speed_resolution_rpm;
  c.plant.unbalance.clear();
  c.plant.disturbances.clear();
  c.chain.noise_rms_m = 0.0;
  const io::SimBackend backend(c);
  std::vector<CMat> g;
  g.reserve(f.size());
  for (double v : f) g.push_back(backend.current_to_sensor_frf(v, 0.0));
  return g;
}

ident::Pairs in_plane_pairs() {
  ident::Pairs p;
  for (int plane = 0; plane < 2; ++plane)
    for (int i : {plane, plane + 2})
      for (int j : {plane, plane + 2}) p.emplace_back(i, j);
  return p;
}

RigValidationResult validate_rig_model(const io::SimBackendConfig& nominal, const ident::FrfData& measured,
                                       const RigValidationOptions& o) {
  RigValidationResult r;
  r.nominal = rig_parameters(nominal);
  r.pairs = in_plane_pairs();
  const size_t nb = r.nominal.kx_n_m.size();
  std::vector<ident::FitParameter> params;
  // Which entry of the parameter vector feeds which physical parameter.
  struct Slot {
    enum Kind { kKx, kKi, kDelay, kAmp } kind;
    size_t bearing;
  };
  std::vector<Slot> slots;
  for (size_t b = 0; b < nb; ++b) {
    const std::string n = nominal.rotor.ambs[b].name.empty() ? std::to_string(b + 1) : nominal.rotor.ambs[b].name;
    if (o.fit_kx) {
      params.push_back({"kx_n_m[" + n + "]", r.nominal.kx_n_m[b], 0.05 * std::abs(r.nominal.kx_n_m[b]), 0.2 * r.nominal.kx_n_m[b], 5 * r.nominal.kx_n_m[b]});
      slots.push_back({Slot::kKx, b});
    }
    if (o.fit_ki) {
      params.push_back({"ki_n_a[" + n + "]", r.nominal.ki_n_a[b], 0.05 * std::abs(r.nominal.ki_n_a[b]), 0.2 * r.nominal.ki_n_a[b], 5 * r.nominal.ki_n_a[b]});
      slots.push_back({Slot::kKi, b});
    }
  }
  const double ts = nominal.plant.ts_s;
  if (o.fit_delay) {
    params.push_back({"delay_s", r.nominal.delay_s, 0.2 * ts, 0.0, 20 * ts});
    slots.push_back({Slot::kDelay, 0});
  }
  if (o.fit_amplifier_bandwidth) {
    const double a0 = r.nominal.amplifier_bandwidth_hz > 0 ? r.nominal.amplifier_bandwidth_hz : 2000.0;
    params.push_back({"amplifier_bandwidth_hz", a0, 0.1 * a0, 50.0, 0.45 / ts});
    slots.push_back({Slot::kAmp, 0});
  }
  if (params.empty()) throw ConfigError("/fit", "nothing to fit");
  auto to_params = [&](const std::vector<double>& v) {
    RigModelParameters p = r.nominal;
    for (size_t i = 0; i < v.size(); ++i) switch (slots[i].kind) {
        case Slot::kKx: p.kx_n_m[slots[i].bearing] = v[i]; break;
        case Slot::kKi: p.ki_n_a[slots[i].bearing] = v[i]; break;
        case Slot::kDelay: p.delay_s = v[i]; break;
        case Slot::kAmp: p.amplifier_bandwidth_hz = v[i]; break;
      }
    return p;
  };
  const ident::FrfModel model = [&](const std::vector<double>& v, const std::vector<double>& f) {
    return rig_model_frf(with_parameters(nominal, to_params(v)), f);
  };
  ident::FitOptions fo;
  fo.pairs = r.pairs;
  fo.min_coherence = o.min_coherence;
  fo.max_evaluations = o.max_evaluations;
  r.fit = ident::fit_frf(measured, params, model, fo);
  r.fitted = to_params(r.fit.fitted);
  r.validated = with_parameters(nominal, r.fitted);
  return r;
}

}  // namespace amb::campaign
