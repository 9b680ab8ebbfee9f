#include "app/codec/campaign_commands.hpp"

#include <algorithm>
#include <chrono>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <sstream>

#include "numerics/campaign/frf_campaign.hpp"
#include "numerics/campaign/rig_validation.hpp"
#include "numerics/campaign/runup.hpp"
#include "numerics/campaign/step_test.hpp"
#include "rt/core/error.hpp"
#include "numerics/design/rotor/rotor_plant.hpp"
#include "numerics/ident/excitation.hpp"
#include "numerics/model/fem.hpp"
#include "app/codec/campaign_config.hpp"
#include "app/codec/design_commands.hpp"
#include "app/codec/frf_json.hpp"
#include "app/codec/model_commands.hpp"
#include "app/codec/model_json.hpp"
#include "app/codec/rig_command.hpp"
#include "app/codec/schema.hpp"

namespace amb::codec {

using nlohmann::json;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

design::rotor::Controller request_controller(const json& req) {
  design::rotor::Controller cf;
  if (req.contains("controller")) {
    cf = controller_from_json(req.at("controller"), "/controller");
  } else {
    cf.kind = "pid";
    cf.name = "paper-rig PID";
    cf.ts_s = design::rotor::paper_rig_loop().ts_s;
    cf.pid = design::rotor::paper_rig_pid();
  }
  if (std::abs(cf.ts_s - design::rotor::paper_rig_loop().ts_s) > 1e-12)
    throw ConfigError("/controller/ts_s", "the rig runs at 1e-4 s");
  return cf;
}

campaign::SimRig simulated_rig(const model::RotorDescription& rotor, const json& rig,
                               const design::rotor::Controller& cf) {
  campaign::SimRig r;
  r.backend = paper_rig_sim_config(rotor, rig.value("noise_rms_m", 0.0), rig.value("seed", 1u));
  r.backend.chain.kx_scale = rig.value("kx_scale", 1.0);
  r.backend.chain.ki_scale = rig.value("ki_scale", 1.0);
  if (rig.contains("delay_s")) r.backend.chain.delay_s = rig.at("delay_s").get<double>();
  if (rig.contains("amplifier_bandwidth_hz"))
    r.backend.chain.amplifier_bandwidth_hz = rig.at("amplifier_bandwidth_hz").get<double>();
  r.loop.period_ns = static_cast<std::int64_t>(std::llround(cf.ts_s * 1e9));
  r.safe_controller = [safe = design::rotor::pid_part(cf)] { return design::rotor::rt_controller(safe, 1); };
  if (cf.state_space) r.controller = [cf] { return design::rotor::rt_controller(cf, 2); };
  return r;
}

json paper_rig_truth_json(int seed) {
  return {{"kx_scale", 1.12}, {"ki_scale", 0.93}, {"delay_s", 150e-6}, {"noise_rms_m", 0.5e-6}, {"seed", seed}};
}

json rig_truth_json(const campaign::SimRig& r) {
  return {{"kx_scale", r.backend.chain.kx_scale}, {"ki_scale", r.backend.chain.ki_scale},
          {"delay_s", r.backend.chain.delay_s}, {"amplifier_bandwidth_hz", r.backend.chain.amplifier_bandwidth_hz},
          {"noise_rms_m", r.backend.chain.noise_rms_m}};
}

namespace {

/// The FRF campaign on a private simulated rig (`rig`) or, without one, on
/// the live rig of ctx. The rows of request "resume" are kept as they are
/// (emitted first, as this run's own) and only the other points measured.
json frf_campaign_json(const json& req, const RunContext& ctx, const campaign::SimRig* rig,
                       const io::SimBackendConfig& nominal) {
  campaign::FrfCampaignConfig c = frf_config(req);
  std::map<int, json> rows = resumed_frf_rows(req, c);
  std::int64_t kept_ticks = 0;
  for (const auto& [i, row] : rows) {
    c.skip_points.push_back(i);
    kept_ticks += row.value("ticks", std::int64_t{0});
  }
  const auto t0 = std::chrono::steady_clock::now();
  const auto n = static_cast<double>(c.frequencies_hz.size());
  ctx.report(0, n);
  for (const auto& [i, row] : rows) ctx.emit(row);
  if (!rows.empty()) ctx.report(static_cast<double>(rows.size()), n);
  auto on_point = [&](const campaign::FrfPoint& p, int done, int total) {
    json row = frf_point_json(p);
    ctx.emit(row);
    rows[p.index] = std::move(row);
    ctx.report(done, total);
  };
  campaign::FrfCampaignResult res;
  try {
    if (rig != nullptr) {
      campaign::SimRig r = *rig;
      r.backend.plant.max_speed_rpm = r.backend.plant.speed_resolution_rpm;  // standstill: smallest speed table
      res = campaign::run_frf_campaign(r, c, on_point, ctx.abort);
    } else {
      res = campaign::run_frf_campaign_on(*ctx.rig, c, on_point, ctx.abort);
    }
  } catch (const campaign::CampaignAborted&) {
    throw RunAborted();
  }
  std::vector<json> ordered;
  ordered.reserve(rows.size());
  for (auto& [i, row] : rows) ordered.push_back(std::move(row));
  const double ts = rig != nullptr ? rig->loop.period_s() : ctx.rig->ts_s();
  json out = frf_result_json(ordered, c, kept_ticks + res.ticks, ts, res.threads, req, nominal);
  out["elapsed_s"] = seconds_since(t0);
  if (!c.skip_points.empty())
    out["resumed"] = {{"points_kept", c.skip_points.size()}, {"points_measured", res.points.size()}};
  return out;
}

json step_json(const campaign::StepTestResult& r, const std::vector<double>& res_hz) {
  json e = json::array();
  for (size_t i = 0; i < res_hz.size(); ++i)
    e.push_back({{"frequency_hz", res_hz[i]}, {"energy_um2_s", r.band_energy_m2s[i] * 1e12}});
  json t = json::array(), y = json::array();
  for (size_t i = 0; i < r.trace_t_s.size(); ++i) {
    t.push_back(r.trace_t_s[i]);
    y.push_back(r.trace_y_m[i] * 1e6);
  }
  return {{"peak_um", r.peak_m * 1e6}, {"peak_time_s", r.peak_time_s}, {"settling_time_s", r.settling_time_s},
          {"plateau_um", r.plateau_m * 1e6}, {"dynamic_stiffness_n_m", r.stiffness_n_m}, {"band_energy", e},
          {"trace", {{"t_s", t}, {"y_um", y}}}};
}

/// Resonances of the PID-stabilised plane plant (the modes a step excites
/// with the rotor levitated): oscillatory poles above 5 Hz with zeta < 0.5,
/// below 700 Hz, frequency ascending.
std::vector<double> pid_resonances_hz(const model::RotorDescription& rotor, const design::rotor::Controller& cf) {
  const auto fem = model::assemble(rotor);
  const auto loop = design::rotor::paper_rig_loop();
  const auto sp = design::rotor::pid_stabilised(design::rotor::plane_plant(fem, loop), cf.pid);
  const Eigen::ComplexEigenSolver<Mat> es(sp.continuous.A, false);
  std::vector<double> f;
  for (Eigen::Index i = 0; i < es.eigenvalues().size(); ++i) {
    const cdouble l = es.eigenvalues()(i);
    const double wn = std::abs(l), hz = l.imag() / (2 * kPi);
    if (hz > 5 && hz < 700 && -l.real() / wn < 0.5) f.push_back(hz);
  }
  std::sort(f.begin(), f.end());
  return f;
}

json step_campaign_json(const json& req, const campaign::SimRig& rig, const model::RotorDescription& rotor) {
  campaign::StepTestConfig c = step_test_config(req);
  if (!req.contains("resonance_hz")) {
    design::rotor::Controller pid = request_controller(req);
    if (pid.pid.size() == 1) pid.pid.push_back(pid.pid.front());
    c.resonance_hz = pid_resonances_hz(rotor, pid);
  }
  const auto r = campaign::run_step_test(rig, c);
  json out = step_json(r, c.resonance_hz);
  out["force_n"] = c.force_n;
  out["channel"] = c.channel;
  return out;
}

}  // namespace

model::RotorDescription campaign_rotor(const json& req) {
  if (!req.contains("rotor") && !req.contains("preset")) return request_rotor({{"preset", "paper-rig"}});
  return request_rotor(req);
}

campaign::SimRig request_sim_rig(const json& req) {
  return simulated_rig(campaign_rotor(req), req.value("rig", json::object()), request_controller(req));
}

void check_live(const json& req, const RunContext& ctx) {
  if (ctx.rig == nullptr) throw ConfigError("/live", "only ambd has a live rig; the CLI simulates its own");
  if (req.contains("controller"))
    throw ConfigError("/controller", "a live campaign uses the rig's active controller: activate it first");
  if (req.contains("unbalance_kg_m")) throw ConfigError("/unbalance_kg_m", "the live rig has its own unbalance");
}

json run_frf(const json& req, const RunContext& ctx) {
  validate_schema("frf_request", req);
  if (req.value("live", false)) {
    check_live(req, ctx);
    json out = frf_campaign_json(req, ctx, nullptr, paper_rig_sim_config(campaign_rotor(req)));
    out["rig"] = "live";
    return out;
  }
  const auto rotor = campaign_rotor(req);
  const auto rig = simulated_rig(rotor, req.value("rig", json::object()), request_controller(req));
  json out = frf_campaign_json(req, ctx, &rig, paper_rig_sim_config(rotor));
  out["rig"] = rig_truth_json(rig);
  return out;
}

json run_validation(const json& req, const RunContext& ctx) {
  validate_schema("validation_request", req);
  if (!req.contains("measured")) throw ConfigError("/measured", "the measured FRF (an frf run's result) is required");
  const auto rotor = campaign_rotor(req);
  io::SimBackendConfig nominal = paper_rig_sim_config(rotor);
  const json loop = req.value("loop", json::object());
  if (loop.contains("delay_s")) nominal.chain.delay_s = loop.at("delay_s").get<double>();
  if (loop.contains("amplifier_bandwidth_hz")) nominal.chain.amplifier_bandwidth_hz = loop.at("amplifier_bandwidth_hz").get<double>();
  const ident::FrfData measured = frf_from_json(req.at("measured"), "/measured");
  campaign::RigValidationOptions o;
  const json fit = req.value("fit", json::object());
  o.fit_kx = fit.value("kx", true);
  o.fit_ki = fit.value("ki", true);
  o.fit_delay = fit.value("delay", true);
  o.fit_amplifier_bandwidth = fit.value("amplifier_bandwidth", false);
  o.min_coherence = req.value("min_coherence", o.min_coherence);
  o.max_evaluations = req.value("max_evaluations", o.max_evaluations);
  ctx.check_abort();
  ctx.report(0, 1);
  const auto t0 = std::chrono::steady_clock::now();
  const auto v = campaign::validate_rig_model(nominal, measured, o);
  json params = json::array();
  for (size_t i = 0; i < v.fit.names.size(); ++i)
    params.push_back({{"name", v.fit.names[i]}, {"nominal", v.fit.initial[i]}, {"fitted", v.fit.fitted[i]},
                      {"ci95", v.fit.ci95[i]}, {"ratio", v.fit.fitted[i] / v.fit.initial[i]}});
  auto err = [](const ident::FrfError& e) {
    return json{{"db", e.rms_db}, {"deg", e.rms_deg}, {"max_db", e.max_db}, {"max_deg", e.max_deg}, {"points", e.points}};
  };
  json out;
  out["parameters"] = params;
  out["error_before"] = err(v.fit.error_before);
  out["error_after"] = err(v.fit.error_after);
  out["weighted_error_before"] = err(v.fit.weighted_before);
  out["weighted_error_after"] = err(v.fit.weighted_after);
  out["solver"] = {{"status", v.fit.solver_status}, {"evaluations", v.fit.evaluations}, {"residuals", v.fit.residuals},
                   {"cost_before", v.fit.cost_before}, {"cost_after", v.fit.cost_after}};
  out["frequencies_hz"] = measured.frequencies_hz;
  out["measured_frf"] = measured_frf_summary(req.at("measured"), measured.frequencies_hz.size());
  out["measured"] = frf_json(measured.G);
  out["nominal"] = frf_json(v.fit.initial_frf);
  out["validated"] = frf_json(v.fit.fitted_frf);
  out["pairs"] = json::array();
  for (const auto& [i, j] : v.pairs) out["pairs"].push_back({i, j});
  // The validated model, ready for design-lqg: explicit AMB gains, the loop's delay.
  out["rotor"] = to_json(v.validated.rotor);
  out["loop"] = {{"computation_delay_samples", v.fitted.delay_s / nominal.plant.ts_s},
                 {"amplifier_bandwidth_hz", v.fitted.amplifier_bandwidth_hz}};
  out["elapsed_s"] = seconds_since(t0);
  ctx.report(1, 1);
  return out;
}

json run_step_test(const json& req, const RunContext& ctx) {
  validate_schema("step_test_request", req);
  ctx.check_abort();
  ctx.report(0, 1);
  const auto rotor = campaign_rotor(req);
  json out = step_campaign_json(req, simulated_rig(rotor, req.value("rig", json::object()), request_controller(req)), rotor);
  ctx.report(1, 1);
  return out;
}

}  // namespace amb::codec
