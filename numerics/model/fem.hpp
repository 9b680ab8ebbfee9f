// Finite-element model of a flexible rotor (paper Eq. 1):
//
//   M q'' + (C + Omega G) q' + K q = f
//
// Timoshenko beam elements, 4 DOF per node: lateral displacements x, y and
// the cross-section rotations expressed as slopes tx = dx/dz, ty = dy/dz
// (small angles; tx is the rotation about +y, ty minus the rotation about +x).
// With slopes both bending planes have identical M and K, which lets the
// paper's per-plane reduction (Eq. 3-5) take a diagonal block.
//
// Global DOF order: the x-plane block first, then the y-plane block:
//   q = [x_1, tx_1, x_2, tx_2, ..., x_n, tx_n,  y_1, ty_1, ..., y_n, ty_n].
// The gyroscopic matrix couples the two blocks, G = [0 Gp; -Gp 0], with Gp
// built from the polar inertia (for a disk: Id tx'' + Omega Ip ty' = M_tx,
// Id ty'' - Omega Ip tx' = M_ty, Euler's equations for small tilts); this sign
// makes forward whirl (orbit turning with the spin, x towards y for Omega > 0)
// stiffen with speed, which the tests check against the closed form.
//
// Element matrices (per plane, DOFs [w1, t1, w2, t2]): Friswell, Penny, Garvey,
// Lees, "Dynamics of Rotating Machines", CUP 2010, section 5.4 (after
// Przemieniecki), with the shear parameter Phi = 12 E I / (kappa G A L^2) and
// the shear coefficient of a hollow circle, kappa = 6(1+nu)(1+m^2)^2 /
// ((7+6nu)(1+m^2)^2 + (20+12nu) m^2), m = d_i/d_o (Hutchinson 2001 /
// Cowper 1966). Phi = 0 recovers the Euler-Bernoulli (Rayleigh beam)
// matrices.
//
// The mesh puts a node at every section boundary and every feature position
// and then subdivides each section into at least its requested number of
// elements, so refining is just raising ShaftSection::elements.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "rt/core/types.hpp"
#include "numerics/model/rotor.hpp"

namespace amb::model {

/// What is attached to the rotor when the matrices are combined.
enum class Boundary {
  kFreeFree,      ///< the bare rotor (impulse test hanging on strings)
  kSupported,     ///< + coupling + linear bearings + AMBs as their equivalent bearings
  kAmbLevitated,  ///< + coupling + linear bearings + AMB open-loop stiffness -kx
                  ///<   (the plant a controller must stabilise)
};

/// 4x4 per-plane element matrices for DOFs [w1, t1, w2, t2].
struct BeamElementMatrices {
  Eigen::Matrix4d M_translational, M_rotary, K;
  double shear_parameter = 0.0;  ///< Phi
};

/// Timoshenko element of length L. Stiffness from E, I_k and shear from
/// kappa G A_k (A_k, I_k: stiffness section); mass from rho A_m and rotary
/// inertia from rho I_m (mass section). Phi = 0 when shear is off. The
/// gyroscopic per-plane block is 2 * M_rotary (polar = 2 x diametral for a
/// circular section), placed as [0 Gp; -Gp 0].
BeamElementMatrices timoshenko_element(double length_m, double youngs_pa, double shear_modulus_pa,
                                       double kappa, double area_stiff_m2, double inertia_stiff_m4,
                                       double rho_area_kg_m, double rho_inertia_kg_m, bool shear,
                                       bool rotary);

/// Shear coefficient of a hollow circular section (solid: d_i = 0).
double shear_coefficient(double poisson, double d_outer, double d_inner);

struct Element {
  int node_left = 0;
  double length_m = 0.0;
  double stiffness_outer_d_m = 0.0, stiffness_inner_d_m = 0.0;
  double mass_per_length_kg_m = 0.0;     ///< shaft + sleeve
  double rotary_per_length_kg_m = 0.0;   ///< rho I (shaft + sleeve)
  int section = 0;
  int sleeve = -1;
  double shear_parameter = 0.0;  ///< Phi of the element (0: Euler-Bernoulli)
};

/// Where a point load at z acts on the mesh. At a node (within 1e-9 m) it
/// acts on that node's displacement DOF. Between nodes it acts on the four
/// per-plane DOFs [w1, t1, w2, t2] of the element holding z through the
/// element's shape functions at xi = (z - z1)/L: the consistent load of
/// virtual work, f_i = N_i(xi) F. The shape functions are those the
/// Timoshenko element is built from (interdependent interpolation: w cubic,
/// exact static solutions of the element; Friswell et al. 2010 sec. 5.4.5,
/// Reddy 1997), with Phi the element's shear parameter,
///   N1 = (1 - 3 xi^2 + 2 xi^3 + Phi (1 - xi)) / (1 + Phi)
///   N2 = L (xi - 2 xi^2 + xi^3 + Phi (xi - xi^2)/2) / (1 + Phi)
///   N3 = (3 xi^2 - 2 xi^3 + Phi xi) / (1 + Phi)
///   N4 = L (-xi^2 + xi^3 - Phi (xi - xi^2)/2) / (1 + Phi),
/// which reduce to the cubic Hermite functions for Phi = 0. Because they
/// solve the element's static equations exactly, a static point load
/// between nodes gives the nodal displacements of a mesh with a node there.
struct LoadPoint {
  double z_m = 0.0;
  int node = -1;     ///< the node z sits on, or -1 (between nodes)
  int element = -1;  ///< the element holding z when between nodes
  double xi = 0.0;   ///< (z - z_left) / L in that element
  Eigen::Vector4d weights = Eigen::Vector4d::Zero();  ///< N(xi) on [w1, t1, w2, t2]
};

/// A support whose coefficients depend on frequency (a bearing with a table,
/// or an AMB's equivalent bearing with one): its node and its table, whose
/// columns are the 8 bearing coefficients or the AMB's 2 (stiffness, damping,
/// the same in x and y, no cross terms).
struct TabulatedSupport {
  int node = 0;
  bool amb_equivalent = false;  ///< part of Boundary::kSupported only
  CoefficientTable table;

  /// [kxx, kxy, kyx, kyy, cxx, cxy, cyx, cyy] at frequency w [rad/s].
  [[nodiscard]] std::array<double, 8> coefficients(double frequency_rad_s) const;
};

/// The assembled model. Matrices are n_dof x n_dof, DOF order as above.
///
/// Frequency-dependent supports: K_support and K_amb_equivalent (and the C
/// matrices) hold every tabulated support evaluated at 0 rad/s, so K(b) and
/// C(b) are the static (zero-frequency) matrices, which is what statics and
/// the simulated rig's truth (rt/plant) use. K(b, w) and C(b, w) add each
/// table's change from 0 to w at its node; without tables they are K(b) and
/// C(b) exactly.
struct FemModel {
  std::vector<double> node_z_m;
  std::vector<Element> elements;
  Mat M;           ///< mass (shaft, sleeves, disks, point masses)
  Mat K_struct;    ///< shaft bending stiffness
  Mat C_struct;    ///< structural damping (Rayleigh or modal, see Damping)
  Mat G;           ///< gyroscopic, multiplies Omega [rad/s]; skew-symmetric
  Mat K_support, C_support;  ///< coupling + linear bearings
  Mat K_amb;       ///< AMB open-loop stiffness, -kx on the actuator DOFs
  Mat K_amb_equivalent, C_amb_equivalent;  ///< AMBs as linear bearings (Supported)
  // Nodes of the features, in the order of the description.
  std::vector<int> disk_nodes, amb_actuator_nodes, amb_sensor_nodes, monitor_nodes, bearing_nodes;
  int coupling_node = -1;
  std::vector<double> amb_kx_n_m, amb_ki_n_a;
  double total_mass_kg = 0.0;
  std::vector<TabulatedSupport> tabulated_supports;

  /// True when some support coefficient depends on frequency.
  [[nodiscard]] bool frequency_dependent() const { return !tabulated_supports.empty(); }

  [[nodiscard]] int n_nodes() const { return static_cast<int>(node_z_m.size()); }
  [[nodiscard]] int n_dof() const { return 4 * n_nodes(); }
  [[nodiscard]] int dof_x(int node) const { return 2 * node; }
  [[nodiscard]] int dof_tx(int node) const { return 2 * node + 1; }
  [[nodiscard]] int dof_y(int node) const { return 2 * n_nodes() + 2 * node; }
  [[nodiscard]] int dof_ty(int node) const { return 2 * n_nodes() + 2 * node + 1; }
  /// Node exactly at z (within 1e-9 m); throws ConfigError(field) if none.
  [[nodiscard]] int node_at(double z_m, const std::string& field = "") const;

  /// Where a point load at z acts (see LoadPoint); ConfigError(field) when z
  /// is outside the shaft.
  [[nodiscard]] LoadPoint load_point(double z_m, const std::string& field = "") const;
  /// The consistent nodal load of a transverse force (fx, fy) at a load point,
  /// added into a global load vector (n_dof) in place.
  template <class V, class S>
  void add_point_force(const LoadPoint& p, S fx, S fy, V& F) const {
    if (p.node >= 0) {
      F(dof_x(p.node)) += fx;
      F(dof_y(p.node)) += fy;
      return;
    }
    const int l = elements[static_cast<size_t>(p.element)].node_left;
    const int ix[4] = {dof_x(l), dof_tx(l), dof_x(l + 1), dof_tx(l + 1)};
    const int iy[4] = {dof_y(l), dof_ty(l), dof_y(l + 1), dof_ty(l + 1)};
    for (int k = 0; k < 4; ++k) {
      F(ix[k]) += p.weights(k) * fx;
      F(iy[k]) += p.weights(k) * fy;
    }
  }

  [[nodiscard]] Mat K(Boundary b) const;
  [[nodiscard]] Mat C(Boundary b) const;
  /// K and C with the tabulated supports evaluated at frequency w [rad/s].
  [[nodiscard]] Mat K(Boundary b, double frequency_rad_s) const;
  [[nodiscard]] Mat C(Boundary b, double frequency_rad_s) const;
  /// Force input matrix of the AMB currents, n_dof x (2 n_amb), columns
  /// [i_1x, ..., i_nx, i_1y, ..., i_ny], entries ki.
  [[nodiscard]] Mat amb_current_input() const;
  /// Output matrix picking x and y at the given nodes, rows [x_1..x_k, y_1..y_k].
  [[nodiscard]] Mat displacement_output(const std::vector<int>& nodes) const;
};

/// The mesh node of each disk (where its unbalance acts), from the mesh
/// alone: no matrices are assembled. Validates the description first and
/// throws ConfigError as assemble() does.
std::vector<int> disk_nodes(const RotorDescription& r);

/// The mesh's node positions (z, m, ascending), from the mesh alone; validates
/// the description first. `extra_nodes_m` as for assemble() (the mesh split there).
std::vector<double> mesh_node_positions(const RotorDescription& r, const std::vector<double>& extra_nodes_m = {});

/// The node nearest z among `node_z_m` (features sit on nodes; an arbitrary
/// position takes the nearest). Throws ConfigError(field) when z is outside
/// the shaft.
int nearest_node(const std::vector<double>& node_z_m, double z, const std::string& field);

/// Mesh and assemble. Validates the description first (ConfigError).
/// `extra_nodes_m` are further mesh breakpoints (e.g. where a load acts, so it
/// sits on a node of its own: the mesh is split there, the element that held
/// it becomes two); ConfigError("/extra_nodes_m/<i>") outside the shaft.
FemModel assemble(const RotorDescription& rotor, const std::vector<double>& extra_nodes_m = {});

/// Undamped planar modes of the x-plane block (the y plane is identical for
/// isotropic supports): K_x phi = w^2 M_x phi, sorted ascending; w < 0 is
/// returned for negative eigenvalues (unstable AMB rigid modes), as -sqrt(-lambda).
struct PlanarModes {
  Vec omega_rad_s;  ///< signed: negative for unstable (real-pole) modes
  Mat shapes;       ///< mass-normalised, columns, x-plane DOFs (2 n_nodes)
};
PlanarModes planar_modes(const FemModel& model, Boundary b);
/// The same with the tabulated supports evaluated at frequency w [rad/s]
/// (the undamped modes of the rotor "assembled at" w).
PlanarModes planar_modes(const FemModel& model, Boundary b, double frequency_rad_s);

}  // namespace amb::model
