#include "numerics/model/presets.hpp"

#include "rt/core/units.hpp"

namespace amb::model {

RotorDescription paper_rig_nominal() {
  RotorDescription r;
  r.name = "paper-rig";
  r.materials.push_back({"steel", 7850.0, 2.1e11, 0.3});
  // One 600 mm shaft of 10 mm; 4 sections only so each has its own element
  // density (60 elements in all before the splits at features).
  r.sections.push_back({0.600, 0.010, 0.0, "steel", 60});
  // Disk: a steel wheel 75 mm x 12 mm on the 10 mm shaft; mass and inertias
  // given explicitly (from that geometry) so that updating can fit them.
  {
    const double D = 0.075, di = 0.010, h = 0.012;
    const double m = 7850.0 * kPi / 4.0 * (D * D - di * di) * h;
    Disk d;
    d.name = "disk";
    d.position_m = 0.300;
    d.mass_kg = m;
    d.polar_inertia_kg_m2 = m * (D * D + di * di) / 8.0;
    d.diametral_inertia_kg_m2 = m * (D * D + di * di) / 16.0 + m * h * h / 12.0;
    r.disks.push_back(d);
  }
  // Laminated AMB rotor sleeves 30 mm x 50 mm centred on the actuators; the
  // lamination stack adds mass but little bending stiffness, so the nominal
  // effective diameter is the shaft's own (updating raises it if the test
  // says so).
  r.sleeves.push_back({"amb1-rotor", 0.085, 0.050, 0.030, 0.010, "steel", 0.012});
  r.sleeves.push_back({"amb2-rotor", 0.465, 0.050, 0.030, 0.010, "steel", 0.012});
  // The coupling half-hub that stays on the rotor.
  r.point_masses.push_back({"coupling-hub", 0.0, 0.030});
  Coupling c;
  c.position_m = 0.0;
  c.k_translational_n_m = 2.0e4;
  c.k_rotational_nm_rad = 2.0;
  c.c_translational_ns_m = 5.0;
  c.c_rotational_nms_rad = 0.0;
  r.coupling = c;
  MagnetGeometry mg;
  mg.turns = 150;
  mg.pole_area_m2 = 1.2e-4;
  mg.pole_half_angle_rad = 22.5 * kPi / 180.0;
  mg.nominal_gap_m = 0.4e-3;
  mg.bias_current_a = 1.0;
  Amb a1;
  a1.name = "amb1";
  a1.actuator_position_m = 0.110;
  a1.sensor_position_m = 0.145;
  a1.magnet = mg;
  a1.touchdown_clearance_m = 0.25e-3;
  a1.max_current_a = 2.0;
  // PD-equivalent bearing of the stabilising controller (net of kx), for the
  // Supported boundary; the real PID is designed in numerics/design.
  a1.equivalent_stiffness_n_m = 2.5e5;
  a1.equivalent_damping_ns_m = 60.0;
  Amb a2 = a1;
  a2.name = "amb2";
  a2.actuator_position_m = 0.490;
  a2.sensor_position_m = 0.455;
  r.ambs = {a1, a2};
  r.monitor_planes = {{"amb1", 0.110}, {"disk", 0.300}, {"amb2", 0.490}};
  r.damping.kind = Damping::Kind::kModal;
  r.damping.modal_zeta = 0.005;
  return r;
}

std::vector<MeasuredFrequency> paper_impulse_test() {
  return {{1, 75.0, 1.0}, {2, 251.0, 1.0}, {3, 376.0, 1.0}, {4, 611.0, 1.0}};
}

std::vector<UpdateParameter> paper_update_parameters() {
  return {{"/sleeves/0/effective_diameter_m", 0.010, 0.028},
          {"/sleeves/1/effective_diameter_m", 0.010, 0.028},
          {"/disks/0/mass_kg", 0.3, 1.5},
          {"/disks/0/diametral_inertia_kg_m2", 1e-4, 2e-3}};
}

RotorDescription paper_rig() {
  // Result of update_model(paper_rig_nominal(), paper_update_parameters(),
  // paper_impulse_test()); tests/unit/numerics/model/presets_test.cpp re-runs it.
  RotorDescription r = paper_rig_nominal();
  r.sleeves[0].effective_diameter_m = 0.010701869;
  r.sleeves[1].effective_diameter_m = 0.0100000000;  // at its lower bound: no stiffening
  r.disks[0].mass_kg = 0.360362278;
  r.disks[0].diametral_inertia_kg_m2 = 0.00024887163;
  return r;
}

}  // namespace amb::model
