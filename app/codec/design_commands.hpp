// Controller design and checking, JSON in and out: the CLI's design-pid,
// design-lqg, check and campbell-cl commands and the daemon's controller
// routes (request: schema/design_request.schema.json; controller files:
// schema/controller.schema.json).
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "numerics/design/checks.hpp"
#include "numerics/design/pid.hpp"

namespace amb::codec {

const std::vector<std::string>& design_command_names();
nlohmann::json run_design_command(const std::string& command, const nlohmann::json& request);

/// A controller as the rig runs it: per-AMB PID (x and y alike) plus an
/// optional discrete state-space part, all y [m] -> v, u = -v [A].
struct ControllerFile {
  std::string name, kind;
  double ts_s = 1e-4;
  std::vector<design::PidAxis> pid;
  std::optional<DiscreteStateSpace> state_space;
  nlohmann::json design, checks;
  std::string plant_hash;
};

/// Schema-validated; dimensions checked (ConfigError with pointer + prefix).
ControllerFile controller_from_json(const nlohmann::json& j, const std::string& prefix = "");
nlohmann::json to_json(const ControllerFile& c);

/// The controller's LTI model y -> v (parallel of PID and state space),
/// for `channels` sensor channels (the PID list is repeated if shorter).
DiscreteStateSpace controller_realization(const ControllerFile& c, Eigen::Index channels);

nlohmann::json to_json(const design::LoopCheck& check);

/// FNV-1a 64-bit hash (hex) of a plant's matrices and sample time: which
/// plant a controller was designed and checked for.
std::string plant_hash(const DiscreteStateSpace& plant);

}  // namespace amb::codec
