#include "numerics/model/rotor.hpp"

#include <cmath>
#include <numeric>

#include "rt/core/error.hpp"

namespace amb::model {

double RotorDescription::length_m() const {
  double l = 0.0;
  for (const auto& s : sections) l += s.length_m;
  return l;
}

const Material& RotorDescription::material(const std::string& material_name) const {
  for (const auto& m : materials)
    if (m.name == material_name) return m;
  throw ConfigError("", "unknown material '" + material_name + "'");
}

const std::vector<std::string>& bearing_table_columns() {
  static const std::vector<std::string> c = {"kxx", "kxy", "kyx", "kyy", "cxx", "cxy", "cyx", "cyy"};
  return c;
}

const std::vector<std::string>& amb_equivalent_table_columns() {
  static const std::vector<std::string> c = {"equivalent_stiffness_n_m", "equivalent_damping_ns_m"};
  return c;
}

namespace {

std::string idx(const char* list, size_t i) { return std::string("/") + list + "/" + std::to_string(i); }

void positive(double v, const std::string& field) {
  if (!(v > 0.0) || !std::isfinite(v)) throw ConfigError(field, "must be a finite number > 0");
}
void non_negative(double v, const std::string& field) {
  if (!(v >= 0.0) || !std::isfinite(v)) throw ConfigError(field, "must be a finite number >= 0");
}
void finite(double v, const std::string& field) {
  if (!std::isfinite(v)) throw ConfigError(field, "must be a finite number");
}
void on_shaft(double z, double length, const std::string& field) {
  if (!std::isfinite(z) || z < -1e-12 || z > length + 1e-12)
    throw ConfigError(field, "position " + std::to_string(z) + " m is outside the shaft [0, " +
                                 std::to_string(length) + "] m");
}
void known_material(const RotorDescription& r, const std::string& name, const std::string& field) {
  for (const auto& m : r.materials)
    if (m.name == name) return;
  throw ConfigError(field, "unknown material '" + name + "'");
}

}  // namespace

void validate(const RotorDescription& r) {
  if (r.materials.empty()) throw ConfigError("/materials", "at least one material is required");
  for (size_t i = 0; i < r.materials.size(); ++i) {
    const auto& m = r.materials[i];
    const auto f = idx("materials", i);
    if (m.name.empty()) throw ConfigError(f + "/name", "must not be empty");
    positive(m.density_kg_m3, f + "/density_kg_m3");
    positive(m.youngs_modulus_pa, f + "/youngs_modulus_pa");
    if (!(m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5))
      throw ConfigError(f + "/poisson_ratio", "must be in (-1, 0.5)");
  }
  if (r.sections.empty()) throw ConfigError("/sections", "at least one shaft section is required");
  for (size_t i = 0; i < r.sections.size(); ++i) {
    const auto& s = r.sections[i];
    const auto f = idx("sections", i);
    positive(s.length_m, f + "/length_m");
    positive(s.outer_diameter_m, f + "/outer_diameter_m");
    non_negative(s.inner_diameter_m, f + "/inner_diameter_m");
    if (s.inner_diameter_m >= s.outer_diameter_m)
      throw ConfigError(f + "/inner_diameter_m", "must be smaller than outer_diameter_m");
    if (s.elements < 1) throw ConfigError(f + "/elements", "must be >= 1");
    known_material(r, s.material, f + "/material");
  }
  const double L = r.length_m();
  for (size_t i = 0; i < r.disks.size(); ++i) {
    const auto& d = r.disks[i];
    const auto f = idx("disks", i);
    on_shaft(d.position_m, L, f + "/position_m");
    const bool explicit_mass = d.mass_kg.has_value();
    const bool geometry = d.outer_diameter_m.has_value() || d.thickness_m.has_value();
    if (!explicit_mass && !geometry)
      throw ConfigError(f, "give mass_kg (with inertias) or outer_diameter_m and thickness_m");
    if (explicit_mass) {
      positive(*d.mass_kg, f + "/mass_kg");
      if (!d.polar_inertia_kg_m2) throw ConfigError(f + "/polar_inertia_kg_m2", "required with mass_kg");
      if (!d.diametral_inertia_kg_m2)
        throw ConfigError(f + "/diametral_inertia_kg_m2", "required with mass_kg");
      non_negative(*d.polar_inertia_kg_m2, f + "/polar_inertia_kg_m2");
      non_negative(*d.diametral_inertia_kg_m2, f + "/diametral_inertia_kg_m2");
    } else {
      if (!d.outer_diameter_m) throw ConfigError(f + "/outer_diameter_m", "required with geometry");
      if (!d.thickness_m) throw ConfigError(f + "/thickness_m", "required with geometry");
      positive(*d.outer_diameter_m, f + "/outer_diameter_m");
      positive(*d.thickness_m, f + "/thickness_m");
      const double di = d.inner_diameter_m.value_or(0.0);
      non_negative(di, f + "/inner_diameter_m");
      if (di >= *d.outer_diameter_m)
        throw ConfigError(f + "/inner_diameter_m", "must be smaller than outer_diameter_m");
      known_material(r, d.material, f + "/material");
    }
  }
  for (size_t i = 0; i < r.point_masses.size(); ++i) {
    const auto f = idx("point_masses", i);
    on_shaft(r.point_masses[i].position_m, L, f + "/position_m");
    positive(r.point_masses[i].mass_kg, f + "/mass_kg");
  }
  for (size_t i = 0; i < r.sleeves.size(); ++i) {
    const auto& s = r.sleeves[i];
    const auto f = idx("sleeves", i);
    on_shaft(s.start_m, L, f + "/start_m");
    positive(s.length_m, f + "/length_m");
    on_shaft(s.start_m + s.length_m, L, f + "/length_m");
    positive(s.outer_diameter_m, f + "/outer_diameter_m");
    non_negative(s.inner_diameter_m, f + "/inner_diameter_m");
    if (s.inner_diameter_m >= s.outer_diameter_m)
      throw ConfigError(f + "/inner_diameter_m", "must be smaller than outer_diameter_m");
    non_negative(s.effective_diameter_m, f + "/effective_diameter_m");
    known_material(r, s.material, f + "/material");
  }
  if (r.coupling) {
    on_shaft(r.coupling->position_m, L, "/coupling/position_m");
    non_negative(r.coupling->k_translational_n_m, "/coupling/k_translational_n_m");
    non_negative(r.coupling->k_rotational_nm_rad, "/coupling/k_rotational_nm_rad");
    non_negative(r.coupling->c_translational_ns_m, "/coupling/c_translational_ns_m");
    non_negative(r.coupling->c_rotational_nms_rad, "/coupling/c_rotational_nms_rad");
    non_negative(r.coupling->k_torsional_nm_rad, "/coupling/k_torsional_nm_rad");
    non_negative(r.coupling->k_axial_n_m, "/coupling/k_axial_n_m");
  }
  for (size_t i = 0; i < r.bearings.size(); ++i) {
    on_shaft(r.bearings[i].position_m, L, idx("bearings", i) + "/position_m");
    if (r.bearings[i].table) validate(*r.bearings[i].table, idx("bearings", i), "frequency", bearing_table_columns());
  }
  for (size_t i = 0; i < r.ambs.size(); ++i) {
    const auto& a = r.ambs[i];
    const auto f = idx("ambs", i);
    on_shaft(a.actuator_position_m, L, f + "/actuator_position_m");
    on_shaft(a.sensor_position_m, L, f + "/sensor_position_m");
    if (!(a.kx_n_m && a.ki_n_a) && !a.magnet)
      throw ConfigError(f, "give kx_n_m and ki_n_a, or a magnet geometry");
    if (a.kx_n_m) non_negative(*a.kx_n_m, f + "/kx_n_m");
    if (a.ki_n_a) positive(*a.ki_n_a, f + "/ki_n_a");
    positive(a.touchdown_clearance_m, f + "/touchdown_clearance_m");
    positive(a.max_current_a, f + "/max_current_a");
    // A controlled AMB's net stiffness and damping may be negative (a
    // controller softer than kx, or with phase lag at the frequency of
    // interest): a physical linearisation, only required finite.
    finite(a.equivalent_stiffness_n_m, f + "/equivalent_stiffness_n_m");
    finite(a.equivalent_damping_ns_m, f + "/equivalent_damping_ns_m");
    if (a.equivalent_table) validate(*a.equivalent_table, f, "equivalent_frequency", amb_equivalent_table_columns());
  }
  for (size_t i = 0; i < r.monitor_planes.size(); ++i)
    on_shaft(r.monitor_planes[i].position_m, L, idx("monitor_planes", i) + "/position_m");
  if (r.damping.kind == Damping::Kind::kRayleigh) {
    non_negative(r.damping.alpha_1_s, "/damping/alpha_1_s");
    non_negative(r.damping.beta_s, "/damping/beta_s");
  }
  if (r.damping.kind == Damping::Kind::kModal && !(r.damping.modal_zeta >= 0 && r.damping.modal_zeta < 1))
    throw ConfigError("/damping/modal_zeta", "must be in [0, 1)");
}

}  // namespace amb::model
