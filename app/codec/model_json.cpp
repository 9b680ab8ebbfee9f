#include "app/codec/model_json.hpp"

#include <algorithm>
#include <cmath>

#include "rt/core/error.hpp"
#include "app/codec/schema.hpp"

namespace amb::codec {

using nlohmann::json;
using namespace amb::model;

namespace {

constexpr double kDeg = kPi / 180.0;

template <class T>
void get(const json& j, const char* key, T& out) {
  if (j.contains(key)) out = j.at(key).get<T>();
}
void get_opt(const json& j, const char* key, std::optional<double>& out) {
  if (j.contains(key)) out = j.at(key).get<double>();
}
void put_opt(json& j, const char* key, const std::optional<double>& v) {
  if (v) j[key] = *v;
}

// A coefficient table (numerics/model/coefficient_table.hpp) from an object
// whose coefficients are numbers (constants) or arrays (one value per
// frequency), with frequencies under "<key>_rad_s" or "<key>_rpm". None when
// no frequencies are given; an array coefficient then has no table to belong
// to. Lengths, order and signs are checked by model::validate, with pointers.
std::optional<CoefficientTable> table_from_json(const json& j, const std::string& field, const std::string& key,
                                                const char* interpolation_key, const std::vector<std::string>& columns,
                                                const std::vector<double>& constants) {
  const std::string rad = key + "_rad_s", rpm = key + "_rpm";
  if (j.contains(rad) && j.contains(rpm)) throw ConfigError(field + "/" + rpm, "give " + rad + " or " + rpm + ", not both");
  if (!j.contains(rad) && !j.contains(rpm)) {
    for (const auto& c : columns)
      if (j.contains(c) && j.at(c).is_array())
        throw ConfigError(field + "/" + c, "a table of values needs its frequencies (" + rad + " or " + rpm + ")");
    return std::nullopt;
  }
  CoefficientTable t;
  t.given_in_rpm = j.contains(rpm);
  for (double v : j.at(t.given_in_rpm ? rpm : rad).get<std::vector<double>>())
    t.frequency_rad_s.push_back(t.given_in_rpm ? rpm_to_rad_s(v) : v);
  for (size_t c = 0; c < columns.size(); ++c) {
    const bool array = j.contains(columns[c]) && j.at(columns[c]).is_array();
    t.columns.push_back(array ? j.at(columns[c]).get<std::vector<double>>()
                              : std::vector<double>(t.frequency_rad_s.size(), constants[c]));
  }
  if (j.value(interpolation_key, std::string("linear")) == "pchip") t.interpolation = Interpolation::kPchip;
  return t;
}

// A table back as the description gave it: frequencies in its unit, every
// coefficient as an array.
void put_table(json& j, const CoefficientTable& t, const std::string& key, const char* interpolation_key,
               const std::vector<std::string>& columns) {
  std::vector<double> f;
  for (double w : t.frequency_rad_s) f.push_back(t.given_in_rpm ? rad_s_to_rpm(w) : w);
  j[key + (t.given_in_rpm ? "_rpm" : "_rad_s")] = f;
  for (size_t c = 0; c < columns.size(); ++c) j[columns[c]] = t.columns[c];
  j[interpolation_key] = t.interpolation == Interpolation::kPchip ? "pchip" : "linear";
}

LinearBearing bearing_from_json(const json& b, const std::string& f) {
  LinearBearing x;
  get(b, "name", x.name);
  get(b, "position_m", x.position_m);
  double* k[8] = {&x.kxx, &x.kxy, &x.kyx, &x.kyy, &x.cxx, &x.cxy, &x.cyx, &x.cyy};
  const auto& names = bearing_table_columns();
  for (size_t c = 0; c < 8; ++c)
    if (b.contains(names[c]) && b.at(names[c]).is_number()) *k[c] = b.at(names[c]).get<double>();
  x.table = table_from_json(b, f, "frequency", "interpolation", names, {x.kxx, x.kxy, x.kyx, x.kyy, x.cxx, x.cxy, x.cyx, x.cyy});
  return x;
}

Amb amb_from_json(const json& a, const std::string& f) {
  Amb x;
  get(a, "name", x.name);
  get(a, "actuator_position_m", x.actuator_position_m);
  get(a, "sensor_position_m", x.sensor_position_m);
  get_opt(a, "kx_n_m", x.kx_n_m);
  get_opt(a, "ki_n_a", x.ki_n_a);
  get(a, "touchdown_clearance_m", x.touchdown_clearance_m);
  get(a, "max_current_a", x.max_current_a);
  const auto& names = amb_equivalent_table_columns();
  if (a.contains(names[0]) && a.at(names[0]).is_number()) x.equivalent_stiffness_n_m = a.at(names[0]).get<double>();
  if (a.contains(names[1]) && a.at(names[1]).is_number()) x.equivalent_damping_ns_m = a.at(names[1]).get<double>();
  x.equivalent_table = table_from_json(a, f, "equivalent_frequency", "equivalent_interpolation", names,
                                       {x.equivalent_stiffness_n_m, x.equivalent_damping_ns_m});
  if (a.contains("magnet")) {
    const auto& m = a.at("magnet");
    MagnetGeometry g;
    g.turns = m.at("turns").get<int>();
    g.pole_area_m2 = m.at("pole_area_m2").get<double>();
    g.pole_half_angle_rad = m.at("pole_half_angle_deg").get<double>() * kDeg;
    g.nominal_gap_m = m.at("nominal_gap_m").get<double>();
    g.bias_current_a = m.at("bias_current_a").get<double>();
    x.magnet = g;
  }
  return x;
}

}  // namespace

RotorDescription rotor_from_json(const json& j, const std::string& prefix) {
  validate_schema("rotor", j, prefix);
  RotorDescription r;
  get(j, "name", r.name);
  for (const auto& m : j.at("materials"))
    r.materials.push_back({m.at("name").get<std::string>(), m.at("density_kg_m3").get<double>(),
                           m.at("youngs_modulus_pa").get<double>(), m.at("poisson_ratio").get<double>()});
  for (const auto& s : j.at("sections")) {
    ShaftSection x;
    get(s, "length_m", x.length_m);
    get(s, "outer_diameter_m", x.outer_diameter_m);
    get(s, "inner_diameter_m", x.inner_diameter_m);
    get(s, "material", x.material);
    get(s, "elements", x.elements);
    r.sections.push_back(x);
  }
  if (j.contains("disks"))
    for (const auto& d : j.at("disks")) {
      Disk x;
      get(d, "name", x.name);
      get(d, "position_m", x.position_m);
      get_opt(d, "mass_kg", x.mass_kg);
      get_opt(d, "polar_inertia_kg_m2", x.polar_inertia_kg_m2);
      get_opt(d, "diametral_inertia_kg_m2", x.diametral_inertia_kg_m2);
      get_opt(d, "outer_diameter_m", x.outer_diameter_m);
      get_opt(d, "inner_diameter_m", x.inner_diameter_m);
      get_opt(d, "thickness_m", x.thickness_m);
      get(d, "material", x.material);
      r.disks.push_back(x);
    }
  if (j.contains("point_masses"))
    for (const auto& p : j.at("point_masses")) {
      PointMass x;
      get(p, "name", x.name);
      get(p, "position_m", x.position_m);
      get(p, "mass_kg", x.mass_kg);
      r.point_masses.push_back(x);
    }
  if (j.contains("sleeves"))
    for (const auto& s : j.at("sleeves")) {
      Sleeve x;
      get(s, "name", x.name);
      get(s, "start_m", x.start_m);
      get(s, "length_m", x.length_m);
      get(s, "outer_diameter_m", x.outer_diameter_m);
      get(s, "inner_diameter_m", x.inner_diameter_m);
      get(s, "material", x.material);
      get(s, "effective_diameter_m", x.effective_diameter_m);
      r.sleeves.push_back(x);
    }
  if (j.contains("coupling")) {
    const auto& c = j.at("coupling");
    Coupling x;
    get(c, "position_m", x.position_m);
    get(c, "k_translational_n_m", x.k_translational_n_m);
    get(c, "k_rotational_nm_rad", x.k_rotational_nm_rad);
    get(c, "c_translational_ns_m", x.c_translational_ns_m);
    get(c, "c_rotational_nms_rad", x.c_rotational_nms_rad);
    get(c, "k_torsional_nm_rad", x.k_torsional_nm_rad);
    get(c, "k_axial_n_m", x.k_axial_n_m);
    r.coupling = x;
  }
  if (j.contains("bearings"))
    for (size_t i = 0; i < j.at("bearings").size(); ++i)
      r.bearings.push_back(bearing_from_json(j.at("bearings")[i], prefix + "/bearings/" + std::to_string(i)));
  if (j.contains("ambs"))
    for (size_t i = 0; i < j.at("ambs").size(); ++i)
      r.ambs.push_back(amb_from_json(j.at("ambs")[i], prefix + "/ambs/" + std::to_string(i)));
  if (j.contains("monitor_planes"))
    for (const auto& p : j.at("monitor_planes"))
      r.monitor_planes.push_back({p.at("name").get<std::string>(), p.at("position_m").get<double>()});
  if (j.contains("damping")) {
    const auto& d = j.at("damping");
    const auto kind = d.at("kind").get<std::string>();
    r.damping.kind = kind == "rayleigh" ? Damping::Kind::kRayleigh
                     : kind == "modal"  ? Damping::Kind::kModal
                                        : Damping::Kind::kNone;
    get(d, "alpha_1_s", r.damping.alpha_1_s);
    get(d, "beta_s", r.damping.beta_s);
    get(d, "modal_zeta", r.damping.modal_zeta);
  }
  get(j, "shear_deformation", r.shear_deformation);
  get(j, "rotary_inertia", r.rotary_inertia);
  try {
    validate(r);
  } catch (const ConfigError& e) {
    throw ConfigError(prefix + e.field(), e.detail());
  }
  return r;
}

json to_json(const RotorDescription& r) {
  json j;
  j["name"] = r.name;
  for (const auto& m : r.materials)
    j["materials"].push_back({{"name", m.name}, {"density_kg_m3", m.density_kg_m3},
                              {"youngs_modulus_pa", m.youngs_modulus_pa}, {"poisson_ratio", m.poisson_ratio}});
  for (const auto& s : r.sections)
    j["sections"].push_back({{"length_m", s.length_m}, {"outer_diameter_m", s.outer_diameter_m},
                             {"inner_diameter_m", s.inner_diameter_m}, {"material", s.material},
                             {"elements", s.elements}});
  j["disks"] = json::array();
  for (const auto& d : r.disks) {
    json x = {{"name", d.name}, {"position_m", d.position_m}};
    put_opt(x, "mass_kg", d.mass_kg);
    put_opt(x, "polar_inertia_kg_m2", d.polar_inertia_kg_m2);
    put_opt(x, "diametral_inertia_kg_m2", d.diametral_inertia_kg_m2);
    put_opt(x, "outer_diameter_m", d.outer_diameter_m);
    put_opt(x, "inner_diameter_m", d.inner_diameter_m);
    put_opt(x, "thickness_m", d.thickness_m);
    if (!d.material.empty()) x["material"] = d.material;
    j["disks"].push_back(x);
  }
  j["point_masses"] = json::array();
  for (const auto& p : r.point_masses)
    j["point_masses"].push_back({{"name", p.name}, {"position_m", p.position_m}, {"mass_kg", p.mass_kg}});
  j["sleeves"] = json::array();
  for (const auto& s : r.sleeves)
    j["sleeves"].push_back({{"name", s.name}, {"start_m", s.start_m}, {"length_m", s.length_m},
                            {"outer_diameter_m", s.outer_diameter_m}, {"inner_diameter_m", s.inner_diameter_m},
                            {"material", s.material}, {"effective_diameter_m", s.effective_diameter_m}});
  if (r.coupling)
    j["coupling"] = {{"position_m", r.coupling->position_m},
                     {"k_translational_n_m", r.coupling->k_translational_n_m},
                     {"k_rotational_nm_rad", r.coupling->k_rotational_nm_rad},
                     {"c_translational_ns_m", r.coupling->c_translational_ns_m},
                     {"c_rotational_nms_rad", r.coupling->c_rotational_nms_rad},
                     {"k_torsional_nm_rad", r.coupling->k_torsional_nm_rad},
                     {"k_axial_n_m", r.coupling->k_axial_n_m}};
  j["bearings"] = json::array();
  for (const auto& b : r.bearings) {
    json x = {{"name", b.name}, {"position_m", b.position_m}, {"kxx", b.kxx}, {"kxy", b.kxy}, {"kyx", b.kyx},
              {"kyy", b.kyy}, {"cxx", b.cxx}, {"cxy", b.cxy}, {"cyx", b.cyx}, {"cyy", b.cyy}};
    if (b.table) put_table(x, *b.table, "frequency", "interpolation", bearing_table_columns());
    j["bearings"].push_back(x);
  }
  j["ambs"] = json::array();
  for (const auto& a : r.ambs) {
    json x = {{"name", a.name}, {"actuator_position_m", a.actuator_position_m},
              {"sensor_position_m", a.sensor_position_m}, {"touchdown_clearance_m", a.touchdown_clearance_m},
              {"max_current_a", a.max_current_a}, {"equivalent_stiffness_n_m", a.equivalent_stiffness_n_m},
              {"equivalent_damping_ns_m", a.equivalent_damping_ns_m}};
    put_opt(x, "kx_n_m", a.kx_n_m);
    put_opt(x, "ki_n_a", a.ki_n_a);
    if (a.equivalent_table)
      put_table(x, *a.equivalent_table, "equivalent_frequency", "equivalent_interpolation", amb_equivalent_table_columns());
    if (a.magnet)
      x["magnet"] = {{"turns", a.magnet->turns}, {"pole_area_m2", a.magnet->pole_area_m2},
                     {"pole_half_angle_deg", a.magnet->pole_half_angle_rad / kDeg},
                     {"nominal_gap_m", a.magnet->nominal_gap_m}, {"bias_current_a", a.magnet->bias_current_a}};
    j["ambs"].push_back(x);
  }
  j["monitor_planes"] = json::array();
  for (const auto& p : r.monitor_planes) j["monitor_planes"].push_back({{"name", p.name}, {"position_m", p.position_m}});
  const char* kinds[] = {"none", "rayleigh", "modal"};
  j["damping"] = {{"kind", kinds[static_cast<int>(r.damping.kind)]}, {"alpha_1_s", r.damping.alpha_1_s},
                  {"beta_s", r.damping.beta_s}, {"modal_zeta", r.damping.modal_zeta}};
  j["shear_deformation"] = r.shear_deformation;
  j["rotary_inertia"] = r.rotary_inertia;
  return j;
}

Boundary boundary_from_string(const std::string& s, const std::string& field) {
  if (s == "free-free") return Boundary::kFreeFree;
  if (s == "supported") return Boundary::kSupported;
  if (s == "amb-levitated") return Boundary::kAmbLevitated;
  throw ConfigError(field, "unknown boundary '" + s + "' (free-free, supported, amb-levitated)");
}

const char* to_string(Boundary b) {
  switch (b) {
    case Boundary::kFreeFree: return "free-free";
    case Boundary::kSupported: return "supported";
    case Boundary::kAmbLevitated: return "amb-levitated";
  }
  return "free-free";
}

json matrix_to_json(const Mat& m) {
  json rows = json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    json row = json::array();
    for (Eigen::Index k = 0; k < m.cols(); ++k) row.push_back(m(i, k));
    rows.push_back(row);
  }
  return rows;
}

Mat matrix_from_json(const json& j, const std::string& field) {
  if (!j.is_array()) throw ConfigError(field, "must be an array of rows");
  const Eigen::Index r = static_cast<Eigen::Index>(j.size());
  Eigen::Index c = -1;
  Mat m;
  for (Eigen::Index i = 0; i < r; ++i) {
    const auto& row = j[static_cast<size_t>(i)];
    const std::string f = field + "/" + std::to_string(i);
    if (!row.is_array()) throw ConfigError(f, "must be an array of numbers");
    if (c < 0) {
      c = static_cast<Eigen::Index>(row.size());
      m.resize(r, c);
    } else if (static_cast<Eigen::Index>(row.size()) != c) {
      throw ConfigError(f, "has " + std::to_string(row.size()) + " entries, expected " + std::to_string(c));
    }
    for (Eigen::Index k = 0; k < c; ++k) {
      const auto& v = row[static_cast<size_t>(k)];
      if (!v.is_number()) throw ConfigError(f + "/" + std::to_string(k), "must be a number");
      const double d = v.get<double>();
      if (!std::isfinite(d)) throw ConfigError(f + "/" + std::to_string(k), "must be finite");
      m(i, k) = d;
    }
  }
  if (c < 0) m.resize(0, 0);
  return m;
}

json to_json(const StateSpace& ss) {
  json j = {{"A", matrix_to_json(ss.A)}, {"B", matrix_to_json(ss.B)}, {"C", matrix_to_json(ss.C)},
            {"D", matrix_to_json(ss.D)}};
  if (!ss.input_names.empty()) j["input_names"] = ss.input_names;
  if (!ss.output_names.empty()) j["output_names"] = ss.output_names;
  return j;
}

StateSpace state_space_from_json(const json& j, const std::string& p) {
  if (!j.is_object()) throw ConfigError(p, "must be an object with A, B, C, D");
  for (auto it = j.begin(); it != j.end(); ++it) {
    const auto& k = it.key();
    if (k != "A" && k != "B" && k != "C" && k != "D" && k != "input_names" && k != "output_names")
      throw ConfigError(p + "/" + k, "unknown field '" + k + "'");
  }
  for (const char* k : {"A", "B", "C"})
    if (!j.contains(k)) throw ConfigError(p + "/" + k, "required");
  StateSpace ss;
  ss.A = matrix_from_json(j.at("A"), p + "/A");
  ss.B = matrix_from_json(j.at("B"), p + "/B");
  ss.C = matrix_from_json(j.at("C"), p + "/C");
  const Eigen::Index n = ss.A.rows();
  if (ss.A.cols() != n) throw ConfigError(p + "/A", "must be square");
  if (ss.B.rows() != n) throw ConfigError(p + "/B", "must have as many rows as A (" + std::to_string(n) + ")");
  if (ss.C.cols() != n) throw ConfigError(p + "/C", "must have as many columns as A (" + std::to_string(n) + ")");
  ss.D = j.contains("D") ? matrix_from_json(j.at("D"), p + "/D") : Mat::Zero(ss.C.rows(), ss.B.cols());
  if (ss.D.rows() != ss.C.rows() || ss.D.cols() != ss.B.cols())
    throw ConfigError(p + "/D", "must be " + std::to_string(ss.C.rows()) + " x " + std::to_string(ss.B.cols()));
  if (j.contains("input_names")) ss.input_names = j.at("input_names").get<std::vector<std::string>>();
  if (j.contains("output_names")) ss.output_names = j.at("output_names").get<std::vector<std::string>>();
  return ss;
}

json modes_to_json(const FemModel& m, const std::vector<DampedMode>& modes, bool with_shapes, bool with_fixed_point) {
  json a = json::array();
  for (const auto& d : modes) {
    json x = {{"damped_freq_hz", d.damped_freq_hz}, {"natural_freq_hz", d.natural_freq_hz}, {"zeta", d.zeta},
              {"whirl", to_string(d.whirl)}, {"eigenvalue", {d.eigenvalue.real(), d.eigenvalue.imag()}}};
    if (with_fixed_point)
      x.update({{"coefficient_frequency_hz", d.coefficient_frequency_rad_s / (2 * kPi)},
                {"coefficient_iterations", d.coefficient_iterations},
                {"coefficients_converged", d.coefficients_converged}});
    if (with_shapes) {
      json sx = json::array(), sy = json::array();
      for (int k = 0; k < m.n_nodes(); ++k) {
        sx.push_back({std::abs(d.shape(m.dof_x(k))), std::arg(d.shape(m.dof_x(k)))});
        sy.push_back({std::abs(d.shape(m.dof_y(k))), std::arg(d.shape(m.dof_y(k)))});
      }
      x["shape"] = {{"z_m", m.node_z_m}, {"x_abs_arg", sx}, {"y_abs_arg", sy}};
    }
    a.push_back(x);
  }
  return a;
}

json shape_json(const FemModel& m, const CVec& q) {
  double largest = 0;
  for (int k = 0; k < m.n_nodes(); ++k) largest = std::max(largest, orbit(q(m.dof_x(k)), q(m.dof_y(k))).major_m);
  const double scale = largest > 0 ? 1.0 / largest : 0.0;
  json x = json::array(), y = json::array(), major = json::array(), minor = json::array(), whirl = json::array();
  for (int k = 0; k < m.n_nodes(); ++k) {
    const cdouble a = scale * q(m.dof_x(k)), b = scale * q(m.dof_y(k));
    const OrbitResponse o = orbit(a, b);
    x.push_back({a.real(), a.imag()});
    y.push_back({b.real(), b.imag()});
    major.push_back(o.major_m);
    minor.push_back(o.minor_m);
    const double e = std::norm(a) + std::norm(b);
    const double d = e > 0 ? 2.0 * (a * std::conj(b)).imag() / e : 0.0;
    whirl.push_back(d > 0.05 ? "forward" : (d < -0.05 ? "backward" : "line"));
  }
  return {{"z_m", m.node_z_m}, {"x", x}, {"y", y}, {"major", major}, {"minor", minor}, {"whirl", whirl}};
}

json stations_json(const FemModel& m) {
  auto z = [&m](const std::vector<int>& nodes) {
    json a = json::array();
    for (int n : nodes) a.push_back(m.node_z_m[static_cast<size_t>(n)]);
    return a;
  };
  return {{"disks_m", z(m.disk_nodes)}, {"amb_actuators_m", z(m.amb_actuator_nodes)},
          {"amb_sensors_m", z(m.amb_sensor_nodes)}, {"monitor_planes_m", z(m.monitor_nodes)},
          {"length_m", m.node_z_m.empty() ? 0.0 : m.node_z_m.back()}};
}

json to_json(const CampbellResult& c, bool with_fixed_point) {
  json j;
  j["speeds_rpm"] = c.speeds_rpm;
  j["branches"] = json::array();
  for (const auto& b : c.branches) {
    json f = json::array(), z = json::array();
    for (double v : b.freq_hz) f.push_back(std::isfinite(v) ? json(v) : json());
    for (double v : b.zeta) z.push_back(std::isfinite(v) ? json(v) : json());
    json br = {{"freq_hz", f}, {"zeta", z}, {"whirl", to_string(b.whirl)}};
    if (with_fixed_point) {
      br["coefficient_iterations"] = b.coefficient_iterations;
      br["coefficients_converged"] = json(std::vector<bool>(b.coefficients_converged.begin(), b.coefficients_converged.end()));
    }
    j["branches"].push_back(br);
  }
  j["critical_speeds"] = json::array();
  for (const auto& s : c.critical_speeds)
    j["critical_speeds"].push_back(
        {{"branch", s.branch}, {"speed_rpm", s.speed_rpm}, {"freq_hz", s.freq_hz}, {"whirl", to_string(s.whirl)}});
  return j;
}

json to_json(const FemModel& m, const LoadPoint& p) {
  if (p.node >= 0)
    return {{"position_m", p.z_m}, {"applied", "node"}, {"node", p.node},
            {"node_z_m", m.node_z_m[static_cast<size_t>(p.node)]}};
  const int l = m.elements[static_cast<size_t>(p.element)].node_left;
  return {{"position_m", p.z_m},
          {"applied", "shape-functions"},
          {"element", p.element},
          {"nodes", {l, l + 1}},
          {"nodes_z_m", {m.node_z_m[static_cast<size_t>(l)], m.node_z_m[static_cast<size_t>(l + 1)]}},
          {"xi", p.xi},
          {"weights", {p.weights(0), p.weights(1), p.weights(2), p.weights(3)}}};
}

json to_json(const UnbalanceResponse& u, const std::vector<std::string>& names) {
  json j;
  j["speeds_rpm"] = u.speeds_rpm;
  j["planes"] = json::array();
  for (size_t k = 0; k < u.nodes.size(); ++k) {
    json major = json::array(), phase = json::array(), ax = json::array(), ay = json::array();
    for (const auto& row : u.response) {
      major.push_back(row[k].major_m);
      ax.push_back(std::abs(row[k].x));
      ay.push_back(std::abs(row[k].y));
      phase.push_back(std::arg(row[k].x) * 180.0 / kPi);
    }
    j["planes"].push_back({{"name", k < names.size() ? names[k] : "node" + std::to_string(u.nodes[k])},
                           {"node", u.nodes[k]}, {"orbit_major_m", major}, {"amplitude_x_m", ax},
                           {"amplitude_y_m", ay}, {"phase_x_deg", phase}});
  }
  return j;
}

json to_json(const ResponsePeak& p) {
  json j = {{"speed_rpm", p.speed_rpm}, {"amplitude_m", p.amplitude_m},
            {"separation_margin_pct", p.separation_margin_pct}, {"required_margin_pct", p.required_margin_pct},
            {"inside_operating_range", p.inside_operating_range}, {"margin_ok", p.margin_ok}};
  j["n1_rpm"] = p.n1_rpm ? json(*p.n1_rpm) : json();
  j["n2_rpm"] = p.n2_rpm ? json(*p.n2_rpm) : json();
  j["amplification_factor"] = p.amplification_factor ? json(*p.amplification_factor) : json();
  return j;
}

}  // namespace amb::codec
