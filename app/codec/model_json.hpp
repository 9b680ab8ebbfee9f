// JSON codecs of the model core: rotor descriptions (schema/rotor.schema.json)
// in and out, and the analysis results out. The numerical core knows nothing
// of JSON; this layer maps its plain structs one to one.
#pragma once

#include <nlohmann/json.hpp>

#include "rt/core/error.hpp"
#include "rt/core/types.hpp"
#include "numerics/model/analysis.hpp"
#include "numerics/model/fem.hpp"
#include "numerics/model/reduction.hpp"
#include "numerics/model/rotor.hpp"
#include "numerics/model/updating.hpp"

namespace amb::codec {

/// Schema-validate, convert and validate(). Errors: ConfigError with a JSON
/// pointer prefixed by `prefix`.
model::RotorDescription rotor_from_json(const nlohmann::json& j, const std::string& prefix = "");
nlohmann::json to_json(const model::RotorDescription& r);

/// "free-free" | "supported" | "amb-levitated"
model::Boundary boundary_from_string(const std::string& s, const std::string& field);
const char* to_string(model::Boundary b);

nlohmann::json to_json(const StateSpace& ss);
/// Dimensions checked: ConfigError naming "/A", "/B", ... on mismatch.
StateSpace state_space_from_json(const nlohmann::json& j, const std::string& prefix = "");
nlohmann::json matrix_to_json(const Mat& m);
Mat matrix_from_json(const nlohmann::json& j, const std::string& field);

/// With `with_fixed_point`, each mode also gives coefficient_frequency_hz,
/// coefficient_iterations and coefficients_converged (mode-frequency
/// evaluation of tabulated supports); likewise each Campbell branch its
/// coefficient_iterations and coefficients_converged per speed.
nlohmann::json modes_to_json(const model::FemModel& m, const std::vector<model::DampedMode>& modes,
                             bool with_shapes, bool with_fixed_point = false);
nlohmann::json to_json(const model::CampbellResult& c, bool with_fixed_point = false);
/// A displacement shape (n_dof) along the shaft, scaled so the largest orbit
/// major semi-axis over the nodes is 1: {z_m, x: [[re, im]], y: [[re, im]],
/// major, minor, whirl} per node. Node k moves as x(t) = Re(X e^{i w t}),
/// y(t) = Re(Y e^{i w t}); whirl "forward" (turns with the spin, directivity
/// 2 Im(X conj Y) / (|X|^2 + |Y|^2) > 0.05), "backward" (< -0.05) or "line".
nlohmann::json shape_json(const model::FemModel& m, const CVec& q);
/// Where the shape view marks the rotor's features: {disks_m, amb_actuators_m,
/// amb_sensors_m, monitor_planes_m, length_m}, axial positions of their nodes.
nlohmann::json stations_json(const model::FemModel& m);
/// Where a load was applied: {position_m, applied: "node", node, node_z_m} or
/// {position_m, applied: "shape-functions", element, nodes: [l, r], nodes_z_m, xi, weights}.
nlohmann::json to_json(const model::FemModel& m, const model::LoadPoint& p);

/// Runs a Campbell computation, renaming the numerics' "/n_branches" error to
/// the request's field "/branches" (the CLI and daemon requests name it so).
template <class F>
model::CampbellResult branches_named(F&& campbell_run) {
  try {
    return campbell_run();
  } catch (const ConfigError& e) {
    if (e.field() == "/n_branches") throw ConfigError("/branches", e.detail());
    throw;
  }
}
nlohmann::json to_json(const model::UnbalanceResponse& u, const std::vector<std::string>& names);
nlohmann::json to_json(const model::ResponsePeak& p);

}  // namespace amb::codec
