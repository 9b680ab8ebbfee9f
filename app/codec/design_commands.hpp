// Controller design and checking, JSON in and out: the CLI's design-pid,
// design-lqg, check and campbell-cl commands and the daemon's controller
// routes (request: schema/design_request.schema.json; controller files:
// schema/controller.schema.json).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "numerics/design/checks.hpp"
#include "numerics/design/pid.hpp"
#include "numerics/design/rotor/controller.hpp"

namespace amb::codec {

const std::vector<std::string>& design_command_names();
nlohmann::json run_design_command(const std::string& command, const nlohmann::json& request);

/// A controller file (schema/controller.schema.json): the typed controller
/// (numerics/design/rotor/controller.hpp) and what its design wrote about it,
/// the design inputs and results and the loop checks, kept as JSON (their
/// shape differs per kind; nothing reads them back but clients).
struct ControllerFile {
  design::rotor::Controller controller;
  nlohmann::json design, checks;
};

/// The controller of a file: schema-validated, dimensions checked
/// (ConfigError with pointer + prefix). design and checks are not read.
design::rotor::Controller controller_from_json(const nlohmann::json& j, const std::string& prefix = "");
nlohmann::json to_json(const design::rotor::Controller& c);
nlohmann::json to_json(const ControllerFile& f);

nlohmann::json to_json(const design::LoopCheck& check);

/// FNV-1a 64-bit hash (hex) of a plant's matrices and sample time: which
/// plant a controller was designed and checked for.
std::string plant_hash(const DiscreteStateSpace& plant);

}  // namespace amb::codec
