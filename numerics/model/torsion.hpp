// Torsional and axial models of the rotor, apart from the lateral one.
//
// Torsion and axial motion of a straight shaft decouple from bending in the
// linear theory (no gyroscopic or support coupling), so they are separate
// small models on the lateral model's mesh (one DOF per node each) and their
// modes are reported apart from the lateral modes.
//
// Elements (linear shape functions, consistent mass): torsion of a circular
// section (Saint-Venant; the section stays plane, so Timoshenko and
// Euler-Bernoulli agree), K = G J_k / L [1 -1; -1 1], M = rho J_m L / 6
// [2 1; 1 2], J the polar second moment (stiffness section: the shaft or a
// sleeve's effective diameter; mass section: shaft + sleeve); axial bars
// K = E A_k / L [...], M = rho A_m L / 6 [...]. Disks add their polar inertia
// (torsion) and mass (axial) at their node, point masses their mass (axial);
// the coupling's k_torsional_nm_rad and k_axial_n_m tie its node to ground
// (the drive). Consistent linear elements overestimate a mode of wavenumber
// k by (k h)^2 / 24 relative, h the element length.
#pragma once

#include <vector>

#include "rt/core/types.hpp"
#include "numerics/model/rotor.hpp"

namespace amb::model {

struct TorsionalAxialModel {
  std::vector<double> node_z_m;
  Mat M_torsion, K_torsion;  ///< n_nodes x n_nodes: twist angles [rad]
  Mat M_axial, K_axial;      ///< n_nodes x n_nodes: axial displacements [m]
};

/// On the mesh of assemble(rotor); validates the description (ConfigError).
TorsionalAxialModel assemble_torsional_axial(const RotorDescription& rotor);

struct TorsionalAxialModes {
  Vec torsional_rad_s;  ///< ascending; free-free: the rigid rotation first (~0)
  Vec axial_rad_s;
};

/// Undamped natural frequencies of both models (sqrt of the generalised
/// eigenvalues, negatives from rounding clamped to 0). NumericError when an
/// eigensolver fails.
TorsionalAxialModes torsional_axial_modes(const TorsionalAxialModel& model);

}  // namespace amb::model
