// RigProfile: which rig runs -- its rotor, its AMB gains, its digital loop,
// its limits and its I/O -- as one typed value.
//
// Why it exists: every policy that judges a controller ("may it run now?")
// must judge the rig that actually runs, not a default preset. ambd owns one
// profile for its live rig. It starts from the configuration: on the
// simulated rig that is the truth the simulation plays (ambd --sim-rig: the
// gains and delay differ from the nominal paper rig), on hardware (--io udp)
// the model the operator supplies (--rig-model), else the nominal paper rig.
// A validation run's result (the validated rotor with explicit AMB gains and
// the fitted loop delay) replaces it through the API.
//
// JSON: schema/rig_profile.schema.json. Units SI; delays in samples of ts_s
// inside DigitalLoop (computation_delay_samples), or delay_s in JSON.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "numerics/design/rotor/rotor_plant.hpp"
#include "numerics/model/fem.hpp"
#include "numerics/model/rotor.hpp"

namespace amb::app {

struct RigProfile {
  std::string name = "paper-rig";
  std::string source = "nominal";  ///< "nominal", "simulated truth", "operator model", "validation run N"
  std::string io = "sim";          ///< "sim" | "udp"
  model::RotorDescription rotor;   ///< the rotor as described (nominal AMB gains)
  double kx_scale = 1.0;           ///< model kx / the description's kx
  double ki_scale = 1.0;           ///< model ki / the description's ki
  design::rotor::DigitalLoop loop; ///< sample time, computation delay, amplifier and sensor lags
  double max_speed_rpm = 10000.0;  ///< the speed range the rig may reach (checks sweep 0 .. this)
  double touchdown_clearance_m = 0.25e-3;
  double amplifier_limit_A = 3.0;
  int basis_modes = 24;            ///< pseudo-modes of the checks' plant at speed

  /// The FEM model with the profile's AMB gains (kx, ki scaled).
  [[nodiscard]] model::FemModel fem() const;
};

/// The nominal paper rig (numerics/model/presets.hpp, docs/PAPER_RIG.md).
RigProfile paper_rig_profile();

/// From JSON (schema rig_profile): {"name", "preset" | "rotor", "kx_scale", "ki_scale",
/// "loop": {"delay_s" | "computation_delay_samples", "amplifier_bandwidth_hz",
/// "sensor_bandwidth_hz"}, "max_speed_rpm", "basis_modes"}. Throws ConfigError
/// with a pointer under `prefix`.
RigProfile profile_from_json(const nlohmann::json& j, const std::string& prefix = "");

/// The truth a simulated rig plays (the sim_rig object of ambd --sim-rig:
/// kx_scale, ki_scale, delay_s, amplifier_bandwidth_hz) on the paper rig.
RigProfile simulated_truth_profile(const nlohmann::json& sim_rig);

/// The profile a validation run found: its result's "rotor" (explicit
/// validated AMB gains) and "loop" (computation_delay_samples,
/// amplifier_bandwidth_hz); limits, I/O and speed range kept from `base`.
RigProfile validated_profile(const RigProfile& base, const nlohmann::json& validation_result, long long run_id);

/// Summary for the API: name, source, io, gains, loop, limits, speed range
/// and the rotor description.
nlohmann::json to_json(const RigProfile& p);

}  // namespace amb::app
