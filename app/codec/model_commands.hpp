// The model commands, JSON in and JSON out: the same functions back the CLI
// (`amb modes ...`) and the daemon's model routes, so both validate the same
// way (schema/model_request.schema.json) and answer the same.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "numerics/model/rotor.hpp"

namespace amb::codec {

/// Names of the commands run_model_command accepts.
const std::vector<std::string>& model_command_names();

/// Run "modes", "campbell", "unbalance", "update", "reduce" or "preset" on a
/// request (schema model_request). Throws ConfigError for bad input (JSON
/// pointer into the request), NumericError when a solver fails.
nlohmann::json run_model_command(const std::string& command, const nlohmann::json& request);

/// The rotor of a request: its "rotor" object or its "preset".
model::RotorDescription request_rotor(const nlohmann::json& request);

/// Speeds of a request from "speeds_rpm" or "speed_range" (default 0..10000
/// rpm in 101 steps).
std::vector<double> request_speeds(const nlohmann::json& request);

}  // namespace amb::codec
