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

namespace {

constexpr double kRpm = 2 * kPi / 60;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

ControllerFile request_controller(const json& req) {
  ControllerFile cf;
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

campaign::SimRig sim_rig(const model::RotorDescription& rotor, const json& rig, const ControllerFile& cf) {
  campaign::SimRig r;
  r.backend = paper_rig_sim_config(rotor, rig.value("noise_rms_m", 0.0), rig.value("seed", 1u));
  r.backend.chain.kx_scale = rig.value("kx_scale", 1.0);
  r.backend.chain.ki_scale = rig.value("ki_scale", 1.0);
  if (rig.contains("delay_s")) r.backend.chain.delay_s = rig.at("delay_s").get<double>();
  if (rig.contains("amplifier_bandwidth_hz"))
    r.backend.chain.amplifier_bandwidth_hz = rig.at("amplifier_bandwidth_hz").get<double>();
  r.loop.period_ns = static_cast<std::int64_t>(std::llround(cf.ts_s * 1e9));
  ControllerFile safe = cf;
  safe.kind = "pid";
  safe.state_space.reset();
  r.safe_controller = [safe] { return rt_controller(safe, 1); };
  if (cf.state_space) r.controller = [cf] { return rt_controller(cf, 2); };
  return r;
}

json rig_truth_json(const campaign::SimRig& r) {
  return {{"kx_scale", r.backend.chain.kx_scale}, {"ki_scale", r.backend.chain.ki_scale},
          {"delay_s", r.backend.chain.delay_s}, {"amplifier_bandwidth_hz", r.backend.chain.amplifier_bandwidth_hz},
          {"noise_rms_m", r.backend.chain.noise_rms_m}};
}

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

json runup_json(const campaign::RunupResult& r) {
  json speeds = json::array();
  json planes = json::object();
  for (int p = 0; p < 3; ++p) {
    json amp = json::array(), ph = json::array(), rad = json::array();
    for (const auto& row : r.rows) {
      amp.push_back(row.planes[static_cast<size_t>(p)].amp_m * 1e6);
      ph.push_back(row.planes[static_cast<size_t>(p)].phase_rad * 180 / kPi);
      rad.push_back(row.planes[static_cast<size_t>(p)].radius_m * 1e6);
    }
    planes[campaign::kPlaneNames[static_cast<size_t>(p)]] = {{"amp_um", amp}, {"phase_deg", ph}, {"radius_um", rad}};
  }
  for (const auto& row : r.rows) speeds.push_back(row.speed_rpm);
  json peaks = json::array();
  for (int p = 0; p < 3; ++p)
    for (const auto& pk : r.plane_peaks[static_cast<size_t>(p)]) {
      json j = to_json(pk);
      j["plane"] = campaign::kPlaneNames[static_cast<size_t>(p)];
      j["amp_um"] = pk.amplitude_m * 1e6;
      peaks.push_back(j);
    }
  json rows = json::array();
  for (const auto& t : r.table3) {
    auto opt = [](const std::optional<double>& v, double s) { return v ? json(*v * s) : json(nullptr); };
    rows.push_back({{"plane", t.plane}, {"low_um", t.low_m * 1e6}, {"first_um", opt(t.first_m, 1e6)},
                    {"first_rpm", opt(t.first_rpm, 1)}, {"second_um", opt(t.second_m, 1e6)},
                    {"second_rpm", opt(t.second_rpm, 1)}});
  }
  json resonances = json::array();
  for (const auto& pk : r.peaks) resonances.push_back(pk.speed_rpm);
  json orbits = json::array();
  for (const auto& o : r.orbits) {
    json op = json::object();
    for (int p = 0; p < 3; ++p) {
      json x = json::array(), y = json::array();
      for (double v : o.x_m[static_cast<size_t>(p)]) x.push_back(v * 1e6);
      for (double v : o.y_m[static_cast<size_t>(p)]) y.push_back(v * 1e6);
      op[campaign::kPlaneNames[static_cast<size_t>(p)]] = {{"x_um", x}, {"y_um", y}};
    }
    orbits.push_back({{"label", o.label}, {"speed_rpm", o.speed_rpm}, {"planes", op}});
  }
  return {{"speeds_rpm", speeds}, {"planes", planes}, {"peaks", peaks}, {"resonances_rpm", resonances},
          {"orbits", orbits},
          {"table3", {{"rows", rows}}},
          {"max_radius_um", {{"amb1", r.max_radius_m[0] * 1e6}, {"disk", r.max_radius_m[1] * 1e6}, {"amb2", r.max_radius_m[2] * 1e6}}},
          {"reached_rpm", r.reached_rpm}, {"ticks", r.ticks}, {"rig_time_s", r.rig_time_s}};
}

json row_json(const campaign::RunupRow& row) {
  json planes = json::object();
  for (int p = 0; p < 3; ++p) {
    const auto& pr = row.planes[static_cast<size_t>(p)];
    planes[campaign::kPlaneNames[static_cast<size_t>(p)]] = {
        {"amp_um", pr.amp_m * 1e6}, {"phase_deg", pr.phase_rad * 180 / kPi}, {"radius_um", pr.radius_m * 1e6},
        {"x1x_um", {pr.x_m.real() * 1e6, pr.x_m.imag() * 1e6}}, {"y1x_um", {pr.y_m.real() * 1e6, pr.y_m.imag() * 1e6}}};
  }
  return {{"index", row.index}, {"t_s", row.t_s}, {"speed_rpm", row.speed_rpm}, {"planes", planes}};
}

json runup_campaign_json(const json& req, const RunContext& ctx, campaign::SimRig rig,
                         const model::RotorDescription& rotor, const std::vector<double>* baseline_rpm = nullptr) {
  const campaign::RunupConfig c = runup_config(req);
  campaign::validate(c);
  const double me = req.value("unbalance_kg_m", 1e-5);
  if (me > 0) {
    const auto m = model::assemble(rotor);
    if (m.disk_nodes.empty()) throw ConfigError("/unbalance_kg_m", "the rotor has no disk to put it on");
    rig.backend.plant.unbalance.push_back({m.disk_nodes.front(), me, req.value("unbalance_phase_deg", 0.0) * kPi / 180});
  }
  const auto t0 = std::chrono::steady_clock::now();
  const double total = c.max_rpm;
  campaign::RunupResult r;
  try {
    r = campaign::run_runup(rig, c, [&](const campaign::RunupRow& row) {
      ctx.emit(row_json(row));
      ctx.report(row.speed_rpm, total);
    }, ctx.abort);
  } catch (const campaign::CampaignAborted&) {
    throw RunAborted();
  }
  ctx.report(total, total);
  std::vector<double> requested;
  if (!baseline_rpm && req.contains("table3_at_rpm")) {
    requested = req.at("table3_at_rpm").get<std::vector<double>>();
    baseline_rpm = &requested;
  }
  if (baseline_rpm) r.table3 = campaign::table3(r.rows, c, nullptr, baseline_rpm);
  json out = runup_json(r);
  if (baseline_rpm) out["table3"]["at_baseline_resonances_rpm"] = *baseline_rpm;
  out["unbalance_kg_m"] = me;
  out["accel_rpm_s"] = c.accel_rpm_s;
  out["max_rpm"] = c.max_rpm;
  out["low_speed_rpm"] = c.low_speed_rpm;
  out["elapsed_s"] = seconds_since(t0);
  out["rig"] = rig_truth_json(rig);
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
std::vector<double> pid_resonances_hz(const model::RotorDescription& rotor, const ControllerFile& cf) {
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

std::vector<double> bending_hz(const model::RotorDescription& rotor, size_t n) {
  const json m = run_model_command("modes", {{"rotor", to_json(rotor)}, {"count", static_cast<int>(n + 1)}});
  std::vector<double> f = m.at("bending_hz").get<std::vector<double>>();
  if (f.size() > n) f.resize(n);
  return f;
}

json step_campaign_json(const json& req, const campaign::SimRig& rig, const model::RotorDescription& rotor) {
  campaign::StepTestConfig c = step_test_config(req);
  if (!req.contains("resonance_hz")) {
    ControllerFile pid = request_controller(req);
    if (pid.pid.size() == 1) pid.pid.push_back(pid.pid.front());
    c.resonance_hz = pid_resonances_hz(rotor, pid);
  }
  const auto r = campaign::run_step_test(rig, c);
  json out = step_json(r, c.resonance_hz);
  out["force_n"] = c.force_n;
  out["channel"] = c.channel;
  return out;
}

/// The rotor of a campaign request; the paper rig when neither rotor nor preset is given.
model::RotorDescription campaign_rotor(const json& req) {
  if (!req.contains("rotor") && !req.contains("preset")) return request_rotor({{"preset", "paper-rig"}});
  return request_rotor(req);
}

}  // namespace

campaign::SimRig request_sim_rig(const json& req) {
  return sim_rig(campaign_rotor(req), req.value("rig", json::object()), request_controller(req));
}

namespace {

/// A live campaign runs on the daemon's rig as it is: refuse what only a
/// private simulated rig can honour.
void check_live(const json& req, const RunContext& ctx) {
  if (ctx.rig == nullptr) throw ConfigError("/live", "only ambd has a live rig; the CLI simulates its own");
  if (req.contains("controller"))
    throw ConfigError("/controller", "a live campaign uses the rig's active controller: activate it first");
  if (req.contains("unbalance_kg_m")) throw ConfigError("/unbalance_kg_m", "the live rig has its own unbalance");
}

}  // namespace

json run_frf(const json& req, const RunContext& ctx) {
  validate_schema("frf_request", req);
  if (req.value("live", false)) {
    check_live(req, ctx);
    json out = frf_campaign_json(req, ctx, nullptr, paper_rig_sim_config(campaign_rotor(req)));
    out["rig"] = "live";
    return out;
  }
  const auto rotor = campaign_rotor(req);
  const auto rig = sim_rig(rotor, req.value("rig", json::object()), request_controller(req));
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

json run_runup(const json& req, const RunContext& ctx) {
  validate_schema("runup_request", req);
  if (req.value("live", false)) {
    check_live(req, ctx);
    const campaign::RunupConfig c = runup_config(req);
    campaign::validate(c);
    const auto t0 = std::chrono::steady_clock::now();
    campaign::RunupResult r;
    try {
      r = campaign::run_runup_on(*ctx.rig, c, [&](const campaign::RunupRow& row) {
        ctx.emit(row_json(row));
        ctx.report(row.speed_rpm, c.max_rpm);
      }, ctx.abort);
    } catch (const campaign::CampaignAborted&) {
      throw RunAborted();
    }
    if (req.contains("table3_at_rpm")) {
      const auto at = req.at("table3_at_rpm").get<std::vector<double>>();
      r.table3 = campaign::table3(r.rows, c, nullptr, &at);
    }
    json out = runup_json(r);
    out["accel_rpm_s"] = c.accel_rpm_s;
    out["max_rpm"] = c.max_rpm;
    out["low_speed_rpm"] = c.low_speed_rpm;
    out["elapsed_s"] = seconds_since(t0);
    out["rig"] = "live";
    return out;
  }
  const auto rotor = campaign_rotor(req);
  return runup_campaign_json(req, ctx, sim_rig(rotor, req.value("rig", json::object()), request_controller(req)), rotor);
}

json run_step_test(const json& req, const RunContext& ctx) {
  validate_schema("step_test_request", req);
  ctx.check_abort();
  ctx.report(0, 1);
  const auto rotor = campaign_rotor(req);
  json out = step_campaign_json(req, sim_rig(rotor, req.value("rig", json::object()), request_controller(req)), rotor);
  ctx.report(1, 1);
  return out;
}

namespace {

json with_overrides(json base, const json& over) {
  for (auto it = over.begin(); it != over.end(); ++it) base[it.key()] = it.value();
  return base;
}

/// Table 3 of the three run-ups, each row with its ratios to PID's.
json paper_table3(const json& runups) {
  json t3 = json::array();
  const json& pid_rows = runups.at("PID").at("table3").at("rows");
  for (const char* k : {"PID", "LQG1", "LQG2"}) {
    const json& rows = runups.at(k).at("table3").at("rows");
    for (size_t p = 0; p < rows.size(); ++p) {
      json row = rows[p];
      row["controller"] = k;
      for (const char* f : {"low_um", "first_um", "second_um"}) {
        const json& a = rows[p][f];
        const json& b = pid_rows[p][f];
        row[std::string(f).substr(0, std::string(f).size() - 3) + "_ratio"] =
            a.is_number() && b.is_number() && b.get<double>() > 0 ? json(a.get<double>() / b.get<double>()) : json(nullptr);
      }
      t3.push_back(row);
    }
  }
  return t3;
}

/// The paper's pattern, evaluated on Table 3 (not enforced).
json paper_pattern(const json& t3) {
  auto ratio = [&](const char* k, size_t plane, const char* f) {
    for (const auto& r : t3)
      if (r["controller"] == k && r["plane"] == campaign::kPlaneNames[plane] && r[f].is_number()) return r[f].get<double>();
    return std::nan("");
  };
  // Each criterion: the ratios it looks at, and met = all below (above) the
  // bound, or null when a ratio does not exist (PID shows no such resonance).
  auto criterion = [&](const std::vector<std::pair<const char*, size_t>>& which, const char* field, double bound,
                       bool below) {
    json values = json::array();
    bool met = true, defined = true;
    for (const auto& [k, p] : which) {
      const double v = ratio(k, p, field);
      values.push_back({{"controller", k}, {"plane", campaign::kPlaneNames[p]}, {"ratio", std::isnan(v) ? json() : json(v)}});
      if (std::isnan(v)) defined = false;
      else met = met && (below ? v < bound : v >= bound);
    }
    return json{{"met", defined ? json(met) : json()}, {"bound", bound}, {"values", values}};
  };
  return {
      {"lqg1_first_below_10pct_all_planes", criterion({{"LQG1", 0}, {"LQG1", 1}, {"LQG1", 2}}, "first_ratio", 0.1, true)},
      {"lqg2_first_below_20pct_amb_planes", criterion({{"LQG2", 0}, {"LQG2", 2}}, "first_ratio", 0.2, true)},
      {"lqg2_second_below_50pct_amb_planes", criterion({{"LQG2", 0}, {"LQG2", 2}}, "second_ratio", 0.5, true)},
      {"low_speed_response_grows",
       criterion({{"LQG1", 0}, {"LQG1", 1}, {"LQG1", 2}, {"LQG2", 0}, {"LQG2", 1}, {"LQG2", 2}}, "low_ratio", 1.0, false)}};
}

}  // namespace

json run_paper(const json& req, const RunContext& ctx) {
  validate_schema("paper_request", req);
  const auto t0 = std::chrono::steady_clock::now();
  json model_req = json::object();
  if (req.contains("rotor")) model_req["rotor"] = req.at("rotor");
  else model_req["preset"] = req.value("preset", std::string("paper-rig"));
  const auto rotor = request_rotor(model_req);
  // The rig's truth: the deviations unless given.
  const json rig = with_overrides({{"kx_scale", 1.12}, {"ki_scale", 0.93}, {"delay_s", 150e-6},
                                   {"noise_rms_m", 0.5e-6}, {"seed", req.value("seed", 1)}},
                                  req.value("rig", json::object()));
  const int threads = req.value("threads", 0);
  // Stage weights for progress: FRF 60, validation 10, designs 5, steps 5, run-ups 20.
  double base = 0;
  auto stage = [&](double weight) {
    RunContext c = ctx;
    c.progress = [&ctx, &base, weight](double done, double total) {
      ctx.report(base + weight * (total > 0 ? done / total : 1.0), 100);
    };
    return c;
  };
  auto finish_stage = [&](double weight) {
    base += weight;
    ctx.report(base, 100);
  };
  json out;
  out["model"] = {{"rotor", to_json(rotor)}, {"bending_hz", bending_hz(rotor, 4)}};
  const json pid = run_design_command("design-pid", {{"rotor", to_json(rotor)}});
  out["pid"] = {{"checks", pid.at("checks")}};
  ctx.check_abort();

  // 1. FRF campaign on the rig (the PID levitating).
  json frf_req = with_overrides({{"rotor", to_json(rotor)}, {"controller", pid}, {"rig", rig}, {"threads", threads},
                                 {"seed", req.value("seed", 1)}},
                                req.value("frf", json::object()));
  const json frf = run_frf(frf_req, stage(60));
  finish_stage(60);
  // 2. Validation from the nominal model.
  RunContext vctx = stage(10);
  const json val = run_validation({{"rotor", to_json(rotor)}, {"measured", frf}}, vctx);
  finish_stage(10);
  out["frf"] = {{"points", frf.at("frequencies_hz").size()}, {"ticks", frf.at("ticks")}, {"rig_time_s", frf.at("rig_time_s")},
                {"elapsed_s", frf.at("elapsed_s")}, {"threads", frf.at("threads")}};
  out["validation"] = {{"parameters", val.at("parameters")}, {"error_before", val.at("error_before")},
                       {"error_after", val.at("error_after")}, {"weighted_error_before", val.at("weighted_error_before")},
                       {"weighted_error_after", val.at("weighted_error_after")}, {"loop", val.at("loop")},
                       {"truth", rig}};
  // 3. LQG1 and LQG2 from the validated model.
  json controllers = {{"PID", pid}};
  // Table 2's weights give zone D on the validated model (delay 1.5 samples):
  // these settings (docs/PAPER_RIG.md, from a 90-design study) keep the
  // paper's structure -- modal weights, 6 states -- and stay in zone C.
  const json tuned = {{"LQG1", {{"q_rest", 0.7}, {"qe_scale", 50.0}}}, {"LQG2", {{"q_rest", 1.0}, {"qe_scale", 15.0}}}};
  for (const char* preset : {"LQG1", "LQG2"}) {
    ctx.check_abort();
    json lqg = with_overrides(with_overrides({{"preset", preset}}, tuned.at(preset)), req.value("lqg", json::object()));
    lqg = with_overrides(lqg, req.value(std::string(preset) == "LQG1" ? "lqg1" : "lqg2", json::object()));
    json dreq = {{"rotor", val.at("rotor")},
                 {"loop", {{"computation_delay_samples", val.at("loop").at("computation_delay_samples")}}},
                 {"lqg", lqg}};
    controllers[preset] = run_design_command("design-lqg", dreq);
  }
  finish_stage(5);
  out["designs"] = json::object();
  for (const char* k : {"LQG1", "LQG2"})
    out["designs"][k] = {{"checks", controllers[k].at("checks")}, {"lqg", controllers[k].at("design").value("weights", json())}};
  // 4. Step tests and 5. run-ups on the rig, per controller.
  out["step_tests"] = json::object();
  out["runups"] = json::object();
  for (const char* k : {"PID", "LQG1", "LQG2"}) {
    ctx.check_abort();
    const json sreq = with_overrides({{"rotor", to_json(rotor)}, {"controller", controllers[k]}, {"rig", rig}},
                                     req.value("step", json::object()));
    out["step_tests"][k] = run_step_test(sreq, RunContext{});
  }
  finish_stage(5);
  std::vector<double> pid_resonances;
  for (const char* k : {"PID", "LQG1", "LQG2"}) {
    const json rreq = with_overrides({{"rotor", to_json(rotor)}, {"controller", controllers[k]}, {"rig", rig}},
                                     req.value("runup", json::object()));
    validate_schema("runup_request", rreq);
    RunContext rctx = stage(20.0 / 3);
    // Table 3 compares the controllers at the same modes: the LQG runs are
    // read around PID's resonance speeds (their own peaks are in "peaks").
    json r = runup_campaign_json(rreq, rctx, sim_rig(rotor, rig, controller_from_json(controllers[k], "/controller")),
                                 rotor, std::string(k) == "PID" ? nullptr : &pid_resonances);
    if (std::string(k) == "PID") pid_resonances = r.at("resonances_rpm").get<std::vector<double>>();
    finish_stage(20.0 / 3);
    r.erase("speeds_rpm");  // keep the summary small; the curves are in each run-up's own result
    r.erase("planes");
    r.erase("orbits");
    out["runups"][k] = r;
  }
  // 6. Table 3 with ratios to PID, and the paper's pattern evaluated on it.
  out["table3"] = paper_table3(out["runups"]);
  out["paper_pattern"] = paper_pattern(out["table3"]);
  out["controllers"] = controllers;
  out["elapsed_s"] = seconds_since(t0);
  ctx.report(100, 100);
  return out;
}

std::string table3_csv(const json& r) {
  std::ostringstream s;
  s << "controller,plane,low_um,first_um,first_rpm,second_um,second_rpm,low_ratio,first_ratio,second_ratio\n";
  auto v = [](const json& x) { return x.is_number() ? std::to_string(x.get<double>()) : std::string(); };
  for (const auto& row : r.at("table3"))
    s << row.at("controller").get<std::string>() << ',' << row.at("plane").get<std::string>() << ',' << v(row["low_um"])
      << ',' << v(row["first_um"]) << ',' << v(row["first_rpm"]) << ',' << v(row["second_um"]) << ','
      << v(row["second_rpm"]) << ',' << v(row["low_ratio"]) << ',' << v(row["first_ratio"]) << ','
      << v(row["second_ratio"]) << '\n';
  return s.str();
}

}  // namespace amb::codec
