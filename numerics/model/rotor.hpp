// The rotor description: what a lab writes down about its rotor.
//
// A description is plain data, validated once by `validate()` and then turned
// into finite-element matrices by numerics/model/fem.hpp. It is kept separate from
// the assembled model so that model updating (numerics/model/updating.hpp) can
// change one number (a sleeve's effective diameter, a disk mass) and
// re-assemble, and so the JSON codec (app/codec) maps one-to-one onto it.
//
// Geometry: the shaft axis is z, from z = 0 at the left end to the sum of the
// section lengths. Every feature (disk, sleeve, bearing, AMB actuator, sensor,
// coupling) sits at its own axial position; the mesh puts a node at every
// such position (numerics/model/fem.hpp), so sensors and actuators are never forced
// to be collocated.
//
// Units: SI. Lengths in metres, masses in kg, inertias in kg m^2, stiffness
// in N/m (translational) and N m/rad (rotational), damping in N s/m and
// N m s/rad, currents in A.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "numerics/model/coefficient_table.hpp"

namespace amb::model {

struct Material {
  std::string name;
  double density_kg_m3 = 7850.0;
  double youngs_modulus_pa = 2.1e11;
  double poisson_ratio = 0.3;
};

/// A uniform length of shaft, hollow when inner_diameter_m > 0.
struct ShaftSection {
  double length_m = 0.0;
  double outer_diameter_m = 0.0;
  double inner_diameter_m = 0.0;
  std::string material;
  int elements = 1;  ///< finite elements in this section (>= 1), before splits at features
};

/// A rigid disk. Either give mass and inertias, or geometry (outer/inner
/// diameter, thickness, material) from which they are computed:
///   m = rho pi/4 (D^2 - d^2) h,  Ip = m (D^2 + d^2)/8,  Id = Ip/2 + m h^2/12.
struct Disk {
  std::string name;
  double position_m = 0.0;
  std::optional<double> mass_kg, polar_inertia_kg_m2, diametral_inertia_kg_m2;
  std::optional<double> outer_diameter_m, inner_diameter_m, thickness_m;
  std::string material;  ///< used with geometry
};

struct PointMass {
  std::string name;
  double position_m = 0.0;
  double mass_kg = 0.0;
};

/// The rotor part of an AMB (laminated sleeve) or any press-fitted sleeve: it
/// adds its own mass and rotary inertia (as a tube on the shaft) and stiffens
/// the shaft where it sits: the bending stiffness there is that of a solid
/// section of `effective_diameter_m` (the quantity the paper's impulse test is
/// used to fit, section 2.2). 0 means "no stiffening" (the shaft's own).
struct Sleeve {
  std::string name;
  double start_m = 0.0;
  double length_m = 0.0;
  double outer_diameter_m = 0.0;
  double inner_diameter_m = 0.0;  ///< usually the shaft diameter
  std::string material;
  double effective_diameter_m = 0.0;
};

/// A flexible coupling to a rigid drive: springs and dampers to ground at one
/// node, translational and rotational, the same in x and y.
struct Coupling {
  double position_m = 0.0;
  double k_translational_n_m = 0.0;
  double k_rotational_nm_rad = 0.0;
  double c_translational_ns_m = 0.0;
  double c_rotational_nms_rad = 0.0;
  /// Torsional and axial stiffness to the drive (the torsional/axial model,
  /// numerics/model/torsion.hpp; not part of the lateral matrices).
  double k_torsional_nm_rad = 0.0;
  double k_axial_n_m = 0.0;
};

/// A linear bearing (or a controlled AMB's equivalent): force on the shaft
///   [fx; fy] = -K [x; y] - C [x'; y'],  K = [kxx kxy; kyx kyy], C likewise.
/// The coefficients are constants, or, with `table`, functions of frequency
/// (numerics/model/coefficient_table.hpp): its 8 columns are kxx, kxy, kyx,
/// kyy, cxx, cxy, cyx, cyy (kBearingColumns), and the constants are unused.
struct LinearBearing {
  std::string name;
  double position_m = 0.0;
  double kxx = 0, kxy = 0, kyx = 0, kyy = 0;  ///< N/m
  double cxx = 0, cxy = 0, cyx = 0, cyy = 0;  ///< N s/m
  std::optional<CoefficientTable> table;
};

/// Column names of a bearing's coefficient table, in column order.
const std::vector<std::string>& bearing_table_columns();
/// Column names of an AMB's equivalent-bearing table: stiffness, damping.
const std::vector<std::string>& amb_equivalent_table_columns();

/// Magnet geometry of one radial AMB in differential driving (two opposed
/// horseshoe magnets per axis), from which ki and kx follow (numerics/model/amb.hpp).
struct MagnetGeometry {
  int turns = 0;                 ///< turns of the coil of one horseshoe magnet
  double pole_area_m2 = 0.0;     ///< area of one pole face
  double pole_half_angle_rad = 0.0;  ///< angle between a pole's axis and the force axis
  double nominal_gap_m = 0.0;
  double bias_current_a = 0.0;
};

/// An active magnetic bearing: actuator at one axial position, its
/// displacement sensor at another. Linearised force (paper Eq. 2) on the
/// actuator node, per axis:  f = kx q + ki i,  kx > 0 is the open-loop
/// (negative, destabilising) stiffness. Give either kx and ki directly or the
/// magnet geometry.
struct Amb {
  std::string name;
  double actuator_position_m = 0.0;
  double sensor_position_m = 0.0;
  std::optional<double> kx_n_m, ki_n_a;
  std::optional<MagnetGeometry> magnet;
  double touchdown_clearance_m = 0.25e-3;
  double max_current_a = 2.0;  ///< amplifier limit (control current)
  /// The controlled AMB seen as a linear bearing (an AMB under PD control
  /// behaves as a spring and damper, paper section 3): net stiffness (the
  /// controller's minus kx) and damping, used by Boundary::kSupported, where
  /// the AMB open-loop stiffness is not added separately. 0 = none. Either
  /// may be negative (a controller softer than kx, or one whose phase lag
  /// gives negative damping): a physical linearisation, only finiteness is
  /// checked.
  double equivalent_stiffness_n_m = 0.0;
  double equivalent_damping_ns_m = 0.0;
  /// The equivalent stiffness and damping against frequency (columns
  /// amb_equivalent_table_columns()): a controller's dynamic stiffness
  /// Re H(iw) ki - kx and damping Im H(iw) ki / w vary with w. When set the
  /// two constants above are unused.
  std::optional<CoefficientTable> equivalent_table;
};

/// A plane where the response is monitored (the paper's "mass 1, 2, 3": the
/// two AMB rotors and the disk).
struct MonitorPlane {
  std::string name;
  double position_m = 0.0;
};

/// Structural damping. Rayleigh: C = alpha M + beta K (shaft only, free-free
/// structure). Modal: each free-free flexible mode gets damping ratio
/// `modal_zeta` (rigid-body modes none). Used for the full FEM model; the
/// reduced model of numerics/model/reduction.hpp takes its own modal ratios.
struct Damping {
  enum class Kind { kNone, kRayleigh, kModal } kind = Kind::kNone;
  double alpha_1_s = 0.0;
  double beta_s = 0.0;
  double modal_zeta = 0.0;
};

struct RotorDescription {
  std::string name;
  std::vector<Material> materials;
  std::vector<ShaftSection> sections;
  std::vector<Disk> disks;
  std::vector<PointMass> point_masses;
  std::vector<Sleeve> sleeves;
  std::optional<Coupling> coupling;
  std::vector<LinearBearing> bearings;
  std::vector<Amb> ambs;
  std::vector<MonitorPlane> monitor_planes;
  Damping damping;
  /// Shear correction: true = Timoshenko (shear + rotary inertia), false =
  /// Euler-Bernoulli with rotary inertia (used to show the difference).
  bool shear_deformation = true;
  bool rotary_inertia = true;

  [[nodiscard]] double length_m() const;
  [[nodiscard]] const Material& material(const std::string& name) const;
};

/// Throws amb::ConfigError naming the first offending field as a JSON pointer
/// ("/sections/2/outer_diameter_m"): non-positive lengths and diameters, inner
/// >= outer diameter, a feature outside the shaft, an unknown material, a disk
/// with neither mass nor geometry, an AMB with neither kx/ki nor a magnet,
/// a bad coefficient table (validate(CoefficientTable), e.g.
/// "/bearings/0/frequency_rpm/2" not ascending, "/bearings/0/kxx" of the
/// wrong length, "/ambs/1/equivalent_frequency_rad_s" with one point).
void validate(const RotorDescription& rotor);

}  // namespace amb::model
