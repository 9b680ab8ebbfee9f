#include "app/codec/model_commands.hpp"

#include <cmath>

#include "rt/core/error.hpp"
#include "numerics/model/analysis.hpp"
#include "numerics/model/fem.hpp"
#include "numerics/model/presets.hpp"
#include "numerics/model/reduction.hpp"
#include "numerics/model/updating.hpp"
#include "app/codec/calibration_json.hpp"
#include "app/codec/model_json.hpp"
#include "app/codec/schema.hpp"

namespace amb::codec {

using nlohmann::json;
using namespace amb::model;

const std::vector<std::string>& model_command_names() {
  static const std::vector<std::string> names = {"preset", "modes", "campbell", "unbalance", "update", "reduce"};
  return names;
}

RotorDescription request_rotor(const json& req) {
  const bool has_rotor = req.contains("rotor"), has_preset = req.contains("preset");
  if (has_rotor == has_preset) throw ConfigError("", "give exactly one of 'rotor' or 'preset'");
  if (has_preset) {
    const auto p = req.at("preset").get<std::string>();
    return p == "paper-rig-nominal" ? paper_rig_nominal() : paper_rig();
  }
  return rotor_from_json(req.at("rotor"), "/rotor");
}

std::vector<double> request_speeds(const json& req) {
  if (req.contains("speeds_rpm")) return req.at("speeds_rpm").get<std::vector<double>>();
  double from = 0, to = 10000;
  int n = 101;
  if (req.contains("speed_range")) {
    const auto& r = req.at("speed_range");
    from = r.at("from_rpm").get<double>();
    to = r.at("to_rpm").get<double>();
    n = r.at("count").get<int>();
    if (!(to > from)) throw ConfigError("/speed_range/to_rpm", "must be greater than from_rpm");
  }
  std::vector<double> s(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) s[static_cast<size_t>(k)] = from + (to - from) * k / (n - 1);
  return s;
}

namespace {

Boundary boundary_of(const json& req, Boundary def) {
  return req.contains("boundary") ? boundary_from_string(req.at("boundary").get<std::string>(), "/boundary") : def;
}

int node_of(const FemModel& m, double z, const std::string& field) {
  // Features must sit on nodes; for an arbitrary position pick the nearest.
  int best = 0;
  for (int k = 1; k < m.n_nodes(); ++k)
    if (std::abs(m.node_z_m[static_cast<size_t>(k)] - z) < std::abs(m.node_z_m[static_cast<size_t>(best)] - z)) best = k;
  const double L = m.node_z_m.back();
  if (z < -1e-12 || z > L + 1e-12) throw ConfigError(field, "position is outside the shaft [0, " + std::to_string(L) + "] m");
  return best;
}

json model_summary(const FemModel& m) {
  return {{"nodes", m.n_nodes()}, {"dof", m.n_dof()}, {"total_mass_kg", m.total_mass_kg},
          {"amb_kx_n_m", m.amb_kx_n_m}, {"amb_ki_n_a", m.amb_ki_n_a}};
}

}  // namespace

json run_model_command(const std::string& cmd, const json& req) {
  validate_schema("model_request", req);
  const RotorDescription rotor = request_rotor(req);
  if (cmd == "preset") return to_json(rotor);
  const FemModel m = assemble(rotor);
  json out;
  out["model"] = model_summary(m);
  if (cmd == "modes") {
    const Boundary b = boundary_of(req, Boundary::kFreeFree);
    const double rpm = req.value("speed_rpm", 0.0);
    const int count = req.value("count", 10);
    out["boundary"] = to_string(b);
    out["speed_rpm"] = rpm;
    // Undamped planar frequencies are what an impulse test measures; the
    // damped modes at speed carry whirl and damping.
    const auto pm = planar_modes(m, b);
    json und = json::array();
    for (Eigen::Index j = 0; j < pm.omega_rad_s.size() && j < count; ++j)
      und.push_back(pm.omega_rad_s(j) / (2 * kPi));
    out["undamped_planar_hz"] = und;
    out["bending_hz"] = bending_frequencies_hz(m, b, count);
    out["modes"] = modes_to_json(m, damped_modes(m, b, rpm_to_rad_s(rpm), 2 * count), req.value("shapes", false));
    return out;
  }
  if (cmd == "campbell") {
    const Boundary b = boundary_of(req, Boundary::kSupported);
    const auto c = campbell(m, b, request_speeds(req), req.value("branches", 8), req.value("basis_modes", 24));
    out["boundary"] = to_string(b);
    out["campbell"] = to_json(c);
    return out;
  }
  if (cmd == "unbalance") {
    const Boundary b = boundary_of(req, Boundary::kSupported);
    if (!req.contains("unbalance")) throw ConfigError("/unbalance", "required for the unbalance command");
    std::vector<Unbalance> unb;
    const auto& ju = req.at("unbalance");
    for (size_t i = 0; i < ju.size(); ++i) {
      const auto& u = ju[i];
      const std::string f = "/unbalance/" + std::to_string(i);
      unb.push_back({node_of(m, u.at("position_m").get<double>(), f + "/position_m"),
                     u.at("mass_eccentricity_kg_m").get<double>(), u.value("phase_deg", 0.0) * kPi / 180.0});
    }
    std::vector<int> nodes = m.monitor_nodes;
    std::vector<std::string> names;
    for (const auto& p : rotor.monitor_planes) names.push_back(p.name);
    if (nodes.empty()) {
      nodes = m.amb_sensor_nodes;
      for (size_t k = 0; k < nodes.size(); ++k) names.push_back("sensor" + std::to_string(k + 1));
    }
    const auto speeds = request_speeds(req);
    const auto u = unbalance_response(m, b, speeds, unb, nodes);
    out["boundary"] = to_string(b);
    out["response"] = to_json(u, names);
    double op_min = 0, op_max = speeds.back();
    if (req.contains("operating_range_rpm")) {
      op_min = req.at("operating_range_rpm")[0].get<double>();
      op_max = req.at("operating_range_rpm")[1].get<double>();
      if (!(op_max > op_min)) throw ConfigError("/operating_range_rpm/1", "must be greater than the minimum");
    }
    json peaks = json::array();
    for (size_t k = 0; k < nodes.size(); ++k) {
      std::vector<double> a;
      for (const auto& row : u.response) a.push_back(row[k].major_m);
      json pk = json::array();
      for (const auto& p : find_peaks(speeds, a, op_min, op_max)) pk.push_back(to_json(p));
      peaks.push_back({{"plane", names[k]}, {"peaks", pk}});
    }
    out["api684"] = {{"operating_range_rpm", {op_min, op_max}}, {"planes", peaks}};
    return out;
  }
  if (cmd == "update") {
    // Calibration to operating data (app/codec/calibration_json.hpp); free-free
    // natural frequencies alone are the impulse-test update of before.
    const Boundary b = boundary_of(req, Boundary::kFreeFree);
    const CalibrationRequest cr = calibration_request(req, rotor, b);
    out["boundary"] = to_string(b);
    out["update"] = to_json(calibration::calibrate(rotor, cr.parameters, cr.measurements, cr.options), cr.measurements);
    return out;
  }
  if (cmd == "reduce") {
    PlaneModelOptions o;
    o.boundary = boundary_of(req, Boundary::kAmbLevitated);
    o.n_modes = req.value("n_modes", 10);
    o.flexible_zeta = req.value("flexible_zeta", o.flexible_zeta);
    o.rigid_zeta = req.value("rigid_zeta", o.rigid_zeta);
    if (req.contains("force_positions_m")) {
      const auto& fp = req.at("force_positions_m");
      for (size_t i = 0; i < fp.size(); ++i)
        o.force_nodes.push_back(node_of(m, fp[i].get<double>(), "/force_positions_m/" + std::to_string(i)));
    }
    const auto pm = plane_modal_model(m, o);
    json lam = json::array();
    for (Eigen::Index j = 0; j < pm.lambda.size(); ++j) {
      const double l = pm.lambda(j);
      lam.push_back({{"lambda", l}, {"freq_hz", std::sqrt(std::abs(l)) / (2 * kPi)}, {"unstable", l < 0}});
    }
    out["boundary"] = to_string(o.boundary);
    out["modes"] = lam;
    out["state_space"] = to_json(pm.ss);
    return out;
  }
  throw ConfigError("", "unknown command '" + cmd + "'");
}

}  // namespace amb::codec
