// One sample of a sweep, evaluated: the checks of the controller on the
// sample's plant (or of the controller designed for it), then the optional
// run-up and step test on a simulated rig playing the same sample.
#include <algorithm>
#include <cmath>
#include <limits>

#include "app/codec/campaign_commands.hpp"
#include "app/codec/design_commands.hpp"
#include "app/codec/sweep.hpp"
#include "numerics/campaign/rig_session.hpp"
#include "rt/core/error.hpp"

namespace amb::codec {

using nlohmann::json;

namespace {

double min_of(const json& list, const char* key) {
  double m = std::numeric_limits<double>::infinity();
  for (const auto& e : list)
    if (e.contains(key) && e.at(key).is_number()) m = std::min(m, e.at(key).get<double>());
  return m;
}

json finite_or_null(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// The figures of a loop check (to_json(LoopCheck)).
void check_figures(const json& check, json& row) {
  json& f = row["figures"];
  f["max_pole_modulus"] = check.at("max_pole_modulus");
  double peak = 0;
  for (const auto& s : check.at("sensitivity")) peak = std::max(peak, s.at("peak").get<double>());
  f["sensitivity_peak"] = peak;
  f["min_gain_margin"] = finite_or_null(min_of(check.at("margins"), "gain_margin"));
  f["min_phase_margin_deg"] = finite_or_null(min_of(check.at("margins"), "phase_margin_deg"));
  f["min_delay_margin_s"] = finite_or_null(min_of(check.at("margins"), "delay_margin_s"));
  row["stable"] = check.at("stable");
  row["zone"] = check.at("iso14839_zone");
}

// The simulated rig of a sample: its rotor and loop as the rig's truth.
json campaign_request(const json& options, const json& request, const json& controller, std::uint64_t seed) {
  json r = options;
  r["rotor"] = request.at("rotor");
  r["controller"] = controller;
  const json& loop = request.at("loop");
  json rig = r.value("rig", json::object());
  rig["delay_s"] = loop.at("computation_delay_samples").get<double>() * loop.at("ts_s").get<double>();
  rig["amplifier_bandwidth_hz"] = loop.at("amplifier_bandwidth_hz");
  if (rig.contains("noise_rms_m")) rig["seed"] = seed & 0x7fffffffull;
  r["rig"] = rig;
  return r;
}

void runup_figures(const json& result, json& f) {
  for (const auto& t : result.at("table3").at("rows")) {
    const std::string p = "runup_" + t.at("plane").get<std::string>();
    f[p + "_low_um"] = t.at("low_um");
    f[p + "_first_um"] = t.at("first_um");
    if (t.at("plane") == "disk") {
      f["runup_first_rpm"] = t.at("first_rpm");
      const bool ok = t.at("first_um").is_number() && t.at("low_um").get<double>() > 0;
      f["runup_first_peak_ratio"] = ok ? json(t.at("first_um").get<double>() / t.at("low_um").get<double>()) : json();
    }
  }
  double r = 0;
  for (const auto& [k, v] : result.at("max_radius_um").items()) r = std::max(r, v.get<double>());
  f["runup_max_radius_um"] = r;
}

void campaigns(const json& doc, const json& controller, std::uint64_t seed, json& row) {
  const json& req = doc.at("request");
  const RunContext quiet;
  try {
    if (doc.contains("runup"))
      runup_figures(run_runup(campaign_request(doc.at("runup"), req, controller, seed), quiet), row["figures"]);
    if (doc.contains("step_test")) {
      const json s = run_step_test(campaign_request(doc.at("step_test"), req, controller, seed), quiet);
      row["figures"]["step_peak_um"] = s.at("peak_um");
      row["figures"]["step_settling_time_s"] = s.at("settling_time_s");
    }
  } catch (const campaign::RigFault& e) {
    row["campaign_error"] = std::string("rig fault: ") + e.what();
  }
}

// The checked loop and the controller the campaigns run.
json evaluate_document(const SweepSpec& spec, const json& doc, std::uint64_t seed) {
  const json& req = doc.at("request");
  json row = json::object();
  json controller;
  if (spec.evaluate == "check") {
    check_figures(run_design_command("check", req), row);
    controller = req.at("controller");
  } else {
    json file = run_design_command(spec.evaluate, req);
    check_figures(file.at("checks"), row);
    file.erase("checks");
    file.erase("design");
    controller = std::move(file);
  }
  if (doc.contains("runup") || doc.contains("step_test")) campaigns(doc, controller, seed, row);
  return row;
}

}  // namespace

json evaluate_sample(const SweepSpec& spec, std::size_t i) {
  const auto values = sample_values(spec, i);
  const std::uint64_t seed = sample_seed(spec, i);
  json params = json::object();
  for (size_t j = 0; j < values.size(); ++j) params[spec.parameters[j].name] = values[j];
  json row;
  try {
    row = evaluate_document(spec, sample_document(spec, values), seed);
  } catch (const ConfigError& e) {
    row = {{"error", "invalid sample: " + e.field() + ": " + e.detail()}};
  } catch (const NumericError& e) {
    row = {{"error", std::string("numerical failure: ") + e.what()}};
  }
  row["sample_index"] = i;
  row["seed"] = seed;
  row["parameters"] = params;
  return row;
}

}  // namespace amb::codec
