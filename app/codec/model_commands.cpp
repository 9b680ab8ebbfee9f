#include "app/codec/model_commands.hpp"

#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

#include "rt/core/error.hpp"
#include "numerics/model/analysis.hpp"
#include "numerics/model/fem.hpp"
#include "numerics/model/presets.hpp"
#include "numerics/model/reduction.hpp"
#include "numerics/model/statics.hpp"
#include "numerics/model/torsion.hpp"
#include "numerics/model/updating.hpp"
#include "app/codec/calibration_json.hpp"
#include "app/codec/model_json.hpp"
#include "app/codec/schema.hpp"

namespace amb::codec {

using nlohmann::json;
using namespace amb::model;

const std::vector<std::string>& model_command_names() {
  static const std::vector<std::string> names = {"preset", "modes", "campbell", "unbalance", "update", "reduce", "static"};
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

json model_summary(const FemModel& m) {
  return {{"nodes", m.n_nodes()}, {"dof", m.n_dof()}, {"total_mass_kg", m.total_mass_kg},
          {"amb_kx_n_m", m.amb_kx_n_m}, {"amb_ki_n_a", m.amb_ki_n_a}};
}

// Each command: the request decoded once into typed options (after the
// schema check), then a typed run on the assembled model.

// Where tabulated support coefficients are read (schema: "coefficients").
CoefficientEvaluation coefficient_evaluation(const json& req) {
  CoefficientEvaluation e;
  if (!req.contains("coefficients")) return e;
  const auto& c = req.at("coefficients");
  if (c.value("evaluated_at", std::string("rotor-speed")) == "mode-frequency") e.at = CoefficientEvaluation::At::kModeFrequency;
  e.tolerance = c.value("tolerance", e.tolerance);
  e.max_iterations = c.value("max_iterations", e.max_iterations);
  validate(e);
  return e;
}

// What the answer says about it: the choice, and for the fixed point its
// tolerance, limit and how many modes (branch points) did not converge.
json coefficient_evaluation_json(const FemModel& m, const CoefficientEvaluation& e, int not_converged) {
  const bool per_mode = e.at == CoefficientEvaluation::At::kModeFrequency;
  json j = {{"frequency_dependent", m.frequency_dependent()},
            {"evaluated_at", per_mode ? "mode-frequency" : "rotor-speed"}};
  if (per_mode)
    j.update({{"tolerance", e.tolerance}, {"max_iterations", e.max_iterations}, {"not_converged", not_converged}});
  return j;
}

struct ModesOptions {
  Boundary boundary = Boundary::kFreeFree;
  double speed_rpm = 0.0;
  int count = 10;
  bool shapes = false;
  bool torsional_axial = false;
  CoefficientEvaluation coefficients;
};

ModesOptions modes_options(const json& req) {
  return {boundary_of(req, Boundary::kFreeFree), req.value("speed_rpm", 0.0), req.value("count", 10),
          req.value("shapes", false), req.value("torsional_axial", false), coefficient_evaluation(req)};
}

// The torsional and axial modes, apart from the lateral ones (their own
// models on the same mesh; the coupling's torsional/axial springs included).
void torsional_axial_json(const RotorDescription& rotor, int count, json& out) {
  const auto t = torsional_axial_modes(assemble_torsional_axial(rotor));
  auto hz = [count](const Vec& w) {
    json a = json::array();
    for (Eigen::Index j = 0; j < w.size() && j < count; ++j) a.push_back(w(j) / (2 * kPi));
    return a;
  };
  out["torsional_hz"] = hz(t.torsional_rad_s);
  out["axial_hz"] = hz(t.axial_rad_s);
}

// Each undamped planar mode (x plane; the y plane's is the same) as a shape
// along the shaft, with the rotor's stations to mark: a planar mode moves on a
// line, so its orbits are lines (whirl "line").
json planar_shapes_json(const FemModel& m, const PlanarModes& pm, int count) {
  json a = json::array();
  const Eigen::Index half = m.n_dof() / 2;
  for (Eigen::Index j = 0; j < pm.omega_rad_s.size() && j < count; ++j) {
    CVec q = CVec::Zero(m.n_dof());
    q.head(half) = pm.shapes.col(j).cast<cdouble>();
    a.push_back({{"freq_hz", pm.omega_rad_s(j) / (2 * kPi)}, {"mode_shape", shape_json(m, q)}});
  }
  return {{"modes", a}, {"stations", stations_json(m)}};
}

void modes_json(const FemModel& m, const ModesOptions& o, json& out) {
  out["boundary"] = to_string(o.boundary);
  out["speed_rpm"] = o.speed_rpm;
  // Undamped planar frequencies are what an impulse test measures; the
  // damped modes at speed carry whirl and damping.
  // Tabulated supports: the undamped modes with them read at the speed.
  const double w = rpm_to_rad_s(o.speed_rpm);
  const auto pm = planar_modes(m, o.boundary, w);
  json und = json::array();
  for (Eigen::Index j = 0; j < pm.omega_rad_s.size() && j < o.count; ++j)
    und.push_back(pm.omega_rad_s(j) / (2 * kPi));
  out["undamped_planar_hz"] = und;
  if (o.shapes) out["undamped_planar_shapes"] = planar_shapes_json(m, pm, o.count);
  out["bending_hz"] = bending_frequencies_hz(m, o.boundary, o.count);
  const auto modes = damped_modes(m, o.boundary, w, 2 * o.count, o.coefficients);
  const bool per_mode = m.frequency_dependent() && o.coefficients.at == CoefficientEvaluation::At::kModeFrequency;
  out["modes"] = modes_to_json(m, modes, o.shapes, per_mode);
  out["coefficients"] = coefficient_evaluation_json(
      m, o.coefficients,
      static_cast<int>(std::count_if(modes.begin(), modes.end(), [](const DampedMode& d) { return !d.coefficients_converged; })));
}

struct UnbalanceOptions {
  Boundary boundary = Boundary::kSupported;
  std::vector<Unbalance> unbalance;
  std::vector<double> speeds_rpm;
  std::optional<std::pair<double, double>> operating_range_rpm;  ///< none: 0 .. the top speed
};

UnbalanceOptions unbalance_options(const json& req, const FemModel& m) {
  UnbalanceOptions o;
  o.boundary = boundary_of(req, Boundary::kSupported);
  if (!req.contains("unbalance")) throw ConfigError("/unbalance", "required for the unbalance command");
  const auto& ju = req.at("unbalance");
  for (size_t i = 0; i < ju.size(); ++i) {
    const auto& u = ju[i];
    const std::string f = "/unbalance/" + std::to_string(i);
    const double z = u.at("position_m").get<double>();
    (void)m.load_point(z, f + "/position_m");  // on the shaft
    o.unbalance.push_back(
        Unbalance::at(z, u.at("mass_eccentricity_kg_m").get<double>(), u.value("phase_deg", 0.0) * kPi / 180.0));
  }
  o.speeds_rpm = request_speeds(req);
  if (req.contains("operating_range_rpm")) {
    const auto& r = req.at("operating_range_rpm");
    o.operating_range_rpm = {r[0].get<double>(), r[1].get<double>()};
    if (!(o.operating_range_rpm->second > o.operating_range_rpm->first))
      throw ConfigError("/operating_range_rpm/1", "must be greater than the minimum");
  }
  return o;
}

// Where the unbalance acts: the mesh is split there (a node of its own, so the
// load is exact, not snapped to the nearest node nor spread by shape functions
// over an element whose inertia then moves with it); checked on the shaft
// with the request's pointer before meshing.
// Likewise the reduced model's force inputs (reduce's force_positions_m): a
// node of their own, never the nearest one.
std::vector<double> load_positions(const json& req, const RotorDescription& rotor, const std::string& cmd) {
  std::vector<double> z;
  const bool unb = cmd == "unbalance";
  const char* key = unb ? "unbalance" : "force_positions_m";
  if ((!unb && cmd != "reduce") || !req.contains(key)) return z;
  const double L = rotor.length_m();
  const auto& list = req.at(key);
  for (size_t i = 0; i < list.size(); ++i) {
    const double p = unb ? list[i].at("position_m").get<double>() : list[i].get<double>();
    const std::string f = std::string("/") + key + "/" + std::to_string(i) + (unb ? "/position_m" : "");
    if (!(p >= 0 && p <= L + 1e-12))
      throw ConfigError(f, "position " + std::to_string(p) + " m is outside the shaft [0, " + std::to_string(L) + "] m");
    z.push_back(p);
  }
  return z;
}

void unbalance_json(const RotorDescription& rotor, const FemModel& m, const UnbalanceOptions& o, json& out) {
  std::vector<int> nodes = m.monitor_nodes;
  std::vector<std::string> names;
  for (const auto& p : rotor.monitor_planes) names.push_back(p.name);
  if (nodes.empty()) {
    nodes = m.amb_sensor_nodes;
    for (size_t k = 0; k < nodes.size(); ++k) names.push_back("sensor" + std::to_string(k + 1));
  }
  const auto& speeds = o.speeds_rpm;
  const auto u = unbalance_response(m, o.boundary, speeds, o.unbalance, nodes);
  out["boundary"] = to_string(o.boundary);
  out["unbalance_applied"] = json::array();
  const auto own_mesh = mesh_node_positions(rotor);
  for (const auto& ub : o.unbalance) {
    json a = to_json(m, m.load_point(*ub.position_m));
    a["mesh_split"] = std::none_of(own_mesh.begin(), own_mesh.end(),
                                   [&](double z) { return std::abs(z - *ub.position_m) < 1e-9; });
    out["unbalance_applied"].push_back(a);
  }
  out["response"] = to_json(u, names);
  const auto [op_min, op_max] = o.operating_range_rpm.value_or(std::pair<double, double>{0.0, speeds.back()});
  json peaks = json::array();
  for (size_t k = 0; k < nodes.size(); ++k) {
    std::vector<double> a;
    for (const auto& row : u.response) a.push_back(row[k].major_m);
    json pk = json::array();
    for (const auto& p : find_peaks(speeds, a, op_min, op_max)) pk.push_back(to_json(p));
    peaks.push_back({{"plane", names[k]}, {"peaks", pk}});
  }
  out["api684"] = {{"operating_range_rpm", {op_min, op_max}}, {"planes", peaks}};
}

void campbell_json(const FemModel& m, const json& req, json& out) {
  const Boundary b = boundary_of(req, Boundary::kSupported);
  const CoefficientEvaluation e = coefficient_evaluation(req);
  const auto c = branches_named(
      [&] { return campbell(m, b, request_speeds(req), req.value("branches", 8), req.value("basis_modes", 24), e); });
  const bool per_mode = m.frequency_dependent() && e.at == CoefficientEvaluation::At::kModeFrequency;
  int not_converged = 0;
  for (const auto& br : c.branches)
    not_converged += static_cast<int>(std::count(br.coefficients_converged.begin(), br.coefficients_converged.end(), false));
  out["boundary"] = to_string(b);
  out["campbell"] = to_json(c, per_mode);
  out["coefficients"] = coefficient_evaluation_json(m, e, not_converged);
}

PlaneModelOptions reduce_options(const json& req, const FemModel& m) {
  PlaneModelOptions o;
  o.boundary = boundary_of(req, Boundary::kAmbLevitated);
  o.n_modes = req.value("n_modes", 10);
  o.flexible_zeta = req.value("flexible_zeta", o.flexible_zeta);
  o.rigid_zeta = req.value("rigid_zeta", o.rigid_zeta);
  // The mesh was split at each force position (model_positions), so each is a node.
  if (req.contains("force_positions_m")) {
    const auto& fp = req.at("force_positions_m");
    for (size_t i = 0; i < fp.size(); ++i) o.force_nodes.push_back(m.node_at(fp[i].get<double>()));
  }
  return o;
}

void reduce_json(const RotorDescription& rotor, const FemModel& m, const PlaneModelOptions& o, json& out) {
  out["forces_applied"] = json::array();
  const auto own = mesh_node_positions(rotor);
  for (int n : o.force_nodes) {
    json a = to_json(m, m.load_point(m.node_z_m[static_cast<size_t>(n)]));
    a["mesh_split"] = std::none_of(own.begin(), own.end(), [&](double z) { return std::abs(z - a.at("position_m").get<double>()) < 1e-9; });
    out["forces_applied"].push_back(a);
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
}

StaticOptions static_options(const json& req) {
  StaticOptions o;
  o.boundary = boundary_of(req, Boundary::kSupported);
  if (req.contains("gravity_m_s2")) {
    o.gravity_x_m_s2 = req.at("gravity_m_s2")[0].get<double>();
    o.gravity_y_m_s2 = req.at("gravity_m_s2")[1].get<double>();
  }
  if (req.contains("loads"))
    for (const auto& l : req.at("loads"))
      o.loads.push_back({l.at("position_m").get<double>(), l.at("force_n")[0].get<double>(),
                         l.at("force_n")[1].get<double>()});
  if (req.value("amb_setpoint", std::string("actuator")) == "sensor") o.setpoint = AmbSetpoint::kSensor;
  return o;
}

json axis_json(const AmbAxisPoint& p) {
  return {{"force_n", p.force_n}, {"displacement_m", p.displacement_m}, {"current_a", p.current_a},
          {"kx_n_m", p.kx_n_m}, {"ki_n_a", p.ki_n_a}};
}

// The static deflection at every node and the monitor planes, where each load
// acted, and per AMB (levitated) the operating point of each axis.
void static_json(const RotorDescription& rotor, const FemModel& m, const StaticOptions& o, json& out) {
  const StaticResult s = static_deflection(rotor, m, o);
  out["boundary"] = to_string(o.boundary);
  out["gravity_m_s2"] = {o.gravity_x_m_s2, o.gravity_y_m_s2};
  out["weight_n"] = {s.weight_x_n, s.weight_y_n};
  json x = json::array(), y = json::array();
  for (int n = 0; n < m.n_nodes(); ++n) {
    x.push_back(s.q(m.dof_x(n)));
    y.push_back(s.q(m.dof_y(n)));
  }
  out["deflection"] = {{"z_m", m.node_z_m}, {"x_m", x}, {"y_m", y}};
  out["planes"] = json::array();
  for (size_t k = 0; k < m.monitor_nodes.size(); ++k) {
    const int n = m.monitor_nodes[k];
    out["planes"].push_back({{"name", rotor.monitor_planes[k].name}, {"x_m", s.q(m.dof_x(n))}, {"y_m", s.q(m.dof_y(n))}});
  }
  out["loads_applied"] = json::array();
  for (const auto& p : s.load_points) out["loads_applied"].push_back(to_json(m, p));
  if (o.boundary != Boundary::kAmbLevitated) return;
  out["amb_setpoint"] = o.setpoint == AmbSetpoint::kSensor ? "sensor" : "actuator";
  out["ambs"] = json::array();
  for (size_t a = 0; a < s.ambs.size(); ++a) {
    const auto& p = s.ambs[a];
    const double worst = std::max(std::abs(p.x.current_a), std::abs(p.y.current_a));
    out["ambs"].push_back({{"name", rotor.ambs[a].name}, {"law", p.magnet_law ? "magnet" : "linear"},
                           {"bias_current_a", p.bias_current_a}, {"x", axis_json(p.x)}, {"y", axis_json(p.y)},
                           {"within_amplifier_limit", worst <= rotor.ambs[a].max_current_a},
                           {"within_bias", !p.magnet_law || worst < p.bias_current_a}});
  }
}

}  // namespace

json run_model_command(const std::string& cmd, const json& req) {
  validate_schema("model_request", req);
  const RotorDescription rotor = request_rotor(req);
  if (cmd == "preset") return to_json(rotor);
  const FemModel m = assemble(rotor, load_positions(req, rotor, cmd));
  json out;
  out["model"] = model_summary(m);
  if (cmd == "modes") {
    const ModesOptions o = modes_options(req);
    modes_json(m, o, out);
    if (o.torsional_axial) torsional_axial_json(rotor, o.count, out);
  } else if (cmd == "campbell") {
    campbell_json(m, req, out);
  } else if (cmd == "unbalance") {
    unbalance_json(rotor, m, unbalance_options(req, m), out);
  } else if (cmd == "update") {
    // Calibration to operating data (app/codec/calibration_json.hpp); free-free
    // natural frequencies alone are the impulse-test update of before.
    const Boundary b = boundary_of(req, Boundary::kFreeFree);
    const CalibrationRequest cr = calibration_request(req, rotor, b);
    out["boundary"] = to_string(b);
    out["update"] = to_json(calibration::calibrate(rotor, cr.parameters, cr.measurements, cr.options), cr.measurements);
  } else if (cmd == "static") {
    static_json(rotor, m, static_options(req), out);
  } else if (cmd == "reduce") {
    reduce_json(rotor, m, reduce_options(req, m), out);
  } else {
    throw ConfigError("", "unknown command '" + cmd + "'");
  }
  return out;
}

}  // namespace amb::codec
