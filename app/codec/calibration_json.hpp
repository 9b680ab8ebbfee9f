// `amb update` (and the run kind "update"): calibration to operating data
// (numerics/calibration) from a model request (schema/model_request.schema.json).
//
// Request: the rotor or preset; "parameters" (path, lower, upper, scale); the
// measurements -- "measured" (free-free natural frequencies, as before) and/or
// "measurements" (kind natural_frequency | critical_speed | frf |
// amplitude_ratio, each with weight or sigma); the controller the operating
// data were taken under -- "pid" (a list as design requests take it, one entry
// for every AMB alike) or "controller" (a controller file; its PID part: the
// closed-loop Campbell diagram is defined for PID loops), default the paper
// PID; the paper rig's digital loop; "calibration" (sweep and solver options).
// With the preset and neither parameters nor measurements it is the paper's
// impulse-test update (Table 1).
#pragma once

#include <nlohmann/json.hpp>

#include "numerics/calibration/calibration.hpp"
#include "numerics/model/fem.hpp"
#include "numerics/model/rotor.hpp"

namespace amb::codec {

struct CalibrationRequest {
  std::vector<calibration::Parameter> parameters;
  std::vector<calibration::Measurement> measurements;
  calibration::Options options;
};

/// Decoded and cross-checked (paths resolve, channels, planes, controller);
/// ConfigError with the request's JSON pointer. No fitting.
CalibrationRequest calibration_request(const nlohmann::json& request, const model::RotorDescription& rotor,
                                       model::Boundary boundary);

/// The "update" object: parameters (value, std_error, ci95, determined ...),
/// modes (the natural frequencies, as before), measurements, correlation,
/// identifiability, statistics, updated_rotor.
nlohmann::json to_json(const calibration::Result& result, const std::vector<calibration::Measurement>& measured);

/// The run kind's prepare-time check: the rotor, the schema-valid request
/// decoded as above.
void check_update_request(const nlohmann::json& request);

}  // namespace amb::codec
