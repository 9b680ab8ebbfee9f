#include "app/codec/campaign_config.hpp"

#include <algorithm>
#include <functional>
#include <sstream>
#include <string>

#include "rt/core/error.hpp"
#include "numerics/design/rotor/rotor_plant.hpp"
#include "numerics/ident/excitation.hpp"
#include "rt/loop/loop.hpp"
#include "app/codec/schema.hpp"

namespace amb::codec {

using nlohmann::json;

namespace {

std::string num(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

/// The pointer of a conflict between `a` and `b` in `doc`: the one the client
/// sent (a when both or neither were sent).
std::string blame(const json& doc, const std::string& prefix, const char* a, const char* b) {
  return prefix + "/" + (doc.contains(a) || !doc.contains(b) ? a : b);
}

/// "" when `key` was sent, else " (the default)".
std::string if_default(const json& doc, const char* key) { return doc.contains(key) ? "" : " (the default)"; }

void check_frf_grid(const json& req) {
  if (req.contains("frequencies") && req.contains("frequencies_hz"))
    throw ConfigError("/frequencies", "give frequencies (a grid) or frequencies_hz (a list), not both");
  if (!req.contains("frequencies")) return;
  const json& f = req.at("frequencies");
  const double start = f.value("start_hz", 0.9), stop = f.value("stop_hz", 721.0);
  const double nyquist = 0.5 / design::rotor::paper_rig_loop().ts_s;
  if (f.value("count", 800) > 1 && !(start < stop))
    throw ConfigError(blame(f, "/frequencies", "stop_hz", "start_hz"),
                      "the grid runs from start_hz " + num(start) + " Hz" + if_default(f, "start_hz") +
                          " up to stop_hz " + num(stop) + " Hz" + if_default(f, "stop_hz") + ": start must be below stop");
  if (!(stop < nyquist))
    throw ConfigError(blame(f, "/frequencies", "stop_hz", "start_hz"),
                      "stop_hz " + num(stop) + " Hz is not below the loop's Nyquist frequency " + num(nyquist) + " Hz");
}

void check_frf_records(const json& req, const campaign::FrfCampaignConfig& c) {
  if (c.record_samples <= c.discard_samples + 3)
    throw ConfigError(blame(req, "", "record_samples", "discard_samples"),
                      "record_samples " + std::to_string(c.record_samples) + if_default(req, "record_samples") +
                          " must exceed discard_samples " + std::to_string(c.discard_samples) +
                          if_default(req, "discard_samples") + " by more than 3: the fit needs samples after the discard");
  if (c.method == campaign::FrfCampaignConfig::Method::kMultisine && c.record_samples - c.discard_samples < 16)
    throw ConfigError(blame(req, "", "record_samples", "discard_samples"),
                      "a multisine window (record_samples - discard_samples) needs at least 16 samples");
}

/// Runs `check` on a nested request, its pointers under `prefix`.
void nested(const std::string& prefix, const std::function<void()>& check) {
  try {
    check();
  } catch (const ConfigError& e) {
    throw ConfigError(prefix + e.field(), e.detail());
  }
}

}  // namespace

campaign::FrfCampaignConfig frf_config(const json& req) {
  campaign::FrfCampaignConfig c;
  if (req.contains("frequencies_hz")) {
    c.frequencies_hz = req.at("frequencies_hz").get<std::vector<double>>();
  } else {
    const json f = req.value("frequencies", json::object());
    const auto spacing =
        f.value("spacing", std::string("log")) == "linear" ? ident::Spacing::kLinear : ident::Spacing::kLog;
    nested("/frequencies", [&] {
      c.frequencies_hz = ident::frequency_grid(f.value("start_hz", 0.9), f.value("stop_hz", 721.0),
                                               f.value("count", 800), spacing);
    });
  }
  c.amplitude_A = req.value("amplitude_A", c.amplitude_A);
  c.record_samples = req.value("record_samples", c.record_samples);
  c.discard_samples = req.value("discard_samples", c.discard_samples);
  c.pause_samples = req.value("pause_samples", c.pause_samples);
  c.method = req.value("method", std::string("stepped-sine")) == "multisine"
                 ? campaign::FrfCampaignConfig::Method::kMultisine
                 : campaign::FrfCampaignConfig::Method::kSteppedSine;
  c.multisine_records = req.value("multisine_records", c.multisine_records);
  c.threads = req.value("threads", 0);
  c.lanes = req.value("lanes", 0);
  c.seed = req.value("seed", std::uint64_t{1});
  return c;
}

campaign::RunupConfig runup_config(const json& req) {
  campaign::RunupConfig c;
  c.max_rpm = req.value("max_rpm", c.max_rpm);
  c.accel_rpm_s = req.value("accel_rpm_s", c.accel_rpm_s);
  c.settle_s = req.value("settle_s", c.settle_s);
  c.dwell_s = req.value("dwell_s", c.dwell_s);
  c.block_s = req.value("block_s", c.block_s);
  c.low_speed_rpm = req.value("low_speed_rpm", c.low_speed_rpm);
  if (req.contains("speed_steps_rpm")) {
    c.speed_steps_rpm = req.at("speed_steps_rpm").get<std::vector<double>>();
    if (!req.contains("max_rpm")) c.max_rpm = *std::max_element(c.speed_steps_rpm.begin(), c.speed_steps_rpm.end());
  }
  c.step_dwell_s = req.value("step_dwell_s", c.step_dwell_s);
  c.op_max_rpm = req.value("op_max_rpm", c.max_rpm);
  c.op_min_rpm = req.value("op_min_rpm", 0.8 * c.op_max_rpm);
  return c;
}

campaign::StepTestConfig step_test_config(const json& req) {
  campaign::StepTestConfig c;
  c.force_n = req.value("force_n", c.force_n);
  c.channel = req.value("channel", c.channel);
  c.t_on_s = req.value("t_on_s", c.t_on_s);
  c.duration_s = req.value("duration_s", c.duration_s);
  if (req.contains("resonance_hz")) c.resonance_hz = req.at("resonance_hz").get<std::vector<double>>();
  return c;
}

void check_frf_request(const json& req) {
  check_frf_grid(req);
  const campaign::FrfCampaignConfig c = frf_config(req);
  check_frf_records(req, c);
  campaign::validate(c, design::rotor::paper_rig_loop().ts_s, loop::LoopConfig{}.amplifier_limit_A);
}

void check_runup_request(const json& req) { (void)checked_runup_plan(req); }

campaign::RunupPlan checked_runup_plan(const json& req) {
  const campaign::RunupConfig c = runup_config(req);
  const bool steps_only = req.contains("speed_steps_rpm") && !req.contains("max_rpm");
  const std::string top = steps_only ? "/speed_steps_rpm" : "/max_rpm";
  const std::string top_name = steps_only ? "the largest speed step" : "max_rpm";
  if (!(c.max_rpm > c.low_speed_rpm)) {
    const bool blame_low = req.contains("low_speed_rpm") && !req.contains("max_rpm") && !steps_only;
    throw ConfigError(blame_low ? "/low_speed_rpm" : top,
                      top_name + " " + num(c.max_rpm) + " rpm" + (steps_only ? "" : if_default(req, "max_rpm")) +
                          " must exceed the low-speed row's speed, low_speed_rpm " + num(c.low_speed_rpm) + " rpm" +
                          (req.contains("low_speed_rpm") ? "" : " (the default: Table 3's low-speed row)") +
                          ": the run-up must pass it");
  }
  if (req.contains("table3_at_rpm")) {
    const auto at = req.at("table3_at_rpm").get<std::vector<double>>();
    for (size_t i = 0; i < at.size(); ++i)
      if (!(at[i] > 0 && at[i] <= c.max_rpm))
        throw ConfigError("/table3_at_rpm/" + std::to_string(i),
                          num(at[i]) + " rpm is not in (0, " + top_name + " = " + num(c.max_rpm) +
                              " rpm]: Table 3 is read at speeds the run-up reaches");
  }
  if (!(c.op_min_rpm <= c.op_max_rpm))
    throw ConfigError(blame(req, "", "op_min_rpm", "op_max_rpm"),
                      "the API 684 operating range is op_min_rpm " + num(c.op_min_rpm) + if_default(req, "op_min_rpm") +
                          " to op_max_rpm " + num(c.op_max_rpm) + if_default(req, "op_max_rpm") +
                          ": its lower end must not be above its upper end");
  return campaign::plan_runup(c);
}

void check_step_test_request(const json& req) {
  const campaign::StepTestConfig c = step_test_config(req);
  if (!(c.duration_s > c.t_on_s + c.plateau_to_s))
    throw ConfigError(blame(req, "", "duration_s", "t_on_s"),
                      "duration_s " + num(c.duration_s) + " s" + if_default(req, "duration_s") +
                          " must cover the step at t_on_s " + num(c.t_on_s) + " s" + if_default(req, "t_on_s") +
                          " and the " + num(c.plateau_to_s) + " s plateau window after it");
  campaign::validate(c);
}

void check_validation_request(const json& req) {
  const json fit = req.value("fit", json::object());
  bool any = false;
  for (const char* k : {"kx", "ki", "delay"}) any = any || fit.value(k, true);
  any = any || fit.value("amplifier_bandwidth", false);
  if (!any) throw ConfigError("/fit", "nothing to fit: kx, ki, delay and amplifier_bandwidth are all false");
  if (!req.contains("measured"))
    throw ConfigError("/measured", "the measured FRF is required (ambd: frf_run_id names the frf run to use)");
}

void check_paper_request(const json& req) {
  if (req.contains("frf"))
    nested("/frf", [&] {
      validate_schema("frf_request", req.at("frf"));
      check_frf_request(req.at("frf"));
    });
  if (req.contains("runup"))
    nested("/runup", [&] {
      validate_schema("runup_request", req.at("runup"));
      check_runup_request(req.at("runup"));
    });
  if (req.contains("step"))
    nested("/step", [&] {
      validate_schema("step_test_request", req.at("step"));
      check_step_test_request(req.at("step"));
    });
}

}  // namespace amb::codec
