#include "app/rig_profile.hpp"

#include "rt/core/error.hpp"
#include "numerics/model/presets.hpp"
#include "rt/plant/modal_system.hpp"
#include "app/codec/model_json.hpp"
#include "app/codec/schema.hpp"

namespace amb::app {

using nlohmann::json;

model::FemModel RigProfile::fem() const {
  const model::FemModel nominal = model::assemble(rotor);
  if (kx_scale == 1.0 && ki_scale == 1.0) return nominal;
  return plant::scale_amb_gains(nominal, kx_scale, ki_scale);
}

RigProfile paper_rig_profile() {
  RigProfile p;
  p.rotor = model::paper_rig();
  p.loop = design::rotor::paper_rig_loop();
  return p;
}

namespace {

void apply_loop(const json& l, design::rotor::DigitalLoop& loop) {
  if (l.contains("delay_s")) loop.computation_delay_samples = l.at("delay_s").get<double>() / loop.ts_s;
  if (l.contains("computation_delay_samples"))
    loop.computation_delay_samples = l.at("computation_delay_samples").get<double>();
  if (l.contains("amplifier_bandwidth_hz")) loop.amplifier_bandwidth_hz = l.at("amplifier_bandwidth_hz").get<double>();
  if (l.contains("sensor_bandwidth_hz")) loop.sensor_bandwidth_hz = l.at("sensor_bandwidth_hz").get<double>();
}

}  // namespace

RigProfile profile_from_json(const json& j, const std::string& prefix) {
  codec::validate_schema("rig_profile", j, prefix);
  RigProfile p = paper_rig_profile();
  if (j.contains("rotor")) {
    p.rotor = codec::rotor_from_json(j.at("rotor"), prefix + "/rotor");
    p.name = j.value("name", std::string("operator rotor"));
  } else {
    p.name = j.value("name", j.value("preset", std::string("paper-rig")));
  }
  p.source = j.value("source", std::string("operator model"));
  p.kx_scale = j.value("kx_scale", 1.0);
  p.ki_scale = j.value("ki_scale", 1.0);
  apply_loop(j.value("loop", json::object()), p.loop);
  p.max_speed_rpm = j.value("max_speed_rpm", p.max_speed_rpm);
  p.basis_modes = j.value("basis_modes", p.basis_modes);
  design::rotor::validate(p.loop);
  try {
    (void)p.fem();
  } catch (const ConfigError& e) {
    throw ConfigError(prefix + "/rotor" + e.field(), e.detail());
  }
  return p;
}

RigProfile simulated_truth_profile(const json& sim_rig) {
  RigProfile p = paper_rig_profile();
  p.source = "simulated truth";
  p.kx_scale = sim_rig.value("kx_scale", 1.0);
  p.ki_scale = sim_rig.value("ki_scale", 1.0);
  apply_loop(sim_rig, p.loop);
  design::rotor::validate(p.loop);
  return p;
}

RigProfile validated_profile(const RigProfile& base, const json& result, long long run_id) {
  if (!result.contains("rotor") || !result.contains("loop"))
    throw ConfigError("/validation_run_id", "the run's result has no validated rotor and loop (not a validation run?)");
  RigProfile p = base;
  p.rotor = codec::rotor_from_json(result.at("rotor"), "/result/rotor");
  p.kx_scale = 1.0;  // the validated rotor carries its AMB gains explicitly
  p.ki_scale = 1.0;
  apply_loop(result.at("loop"), p.loop);
  design::rotor::validate(p.loop);
  p.source = "validation run " + std::to_string(run_id);
  return p;
}

json to_json(const RigProfile& p) {
  return {{"name", p.name},
          {"source", p.source},
          {"io", p.io},
          {"kx_scale", p.kx_scale},
          {"ki_scale", p.ki_scale},
          {"loop",
           {{"ts_s", p.loop.ts_s},
            {"computation_delay_samples", p.loop.computation_delay_samples},
            {"delay_s", p.loop.computation_delay_samples * p.loop.ts_s},
            {"amplifier_bandwidth_hz", p.loop.amplifier_bandwidth_hz},
            {"sensor_bandwidth_hz", p.loop.sensor_bandwidth_hz}}},
          {"max_speed_rpm", p.max_speed_rpm},
          {"touchdown_clearance_m", p.touchdown_clearance_m},
          {"amplifier_limit_A", p.amplifier_limit_A},
          {"basis_modes", p.basis_modes},
          {"rotor", codec::to_json(p.rotor)}};
}

}  // namespace amb::app
