// State-space models of the rotor for control design and simulation.
//
// Per-plane modal model (the paper's Eq. 3-5). Neglecting gyroscopics, which
// the paper justifies below 10,000 rpm, the x and y planes decouple; each is a
// 2-input (AMB currents), 2-output (sensors) system. The undamped modes of the
// plane with the AMB open-loop stiffness included, (K - Kx) phi = lambda M phi,
// are mass-normalised (phi' M phi = I), so Phi^-1 M^-1 = Phi' and
//
//   xi'' + D xi' + Lambda xi = Phi' (Ki i + Bf f),   y = C_s Phi xi
//
// with Lambda = diag(lambda_j) (negative for the two unstable rigid modes,
// -w_r^2) and D = diag(2 zeta_j |w_j|). State x = [xi; xi'], so
//   A = [0 I; -Lambda -D],  B = [0; Phi' Bu],  C = [Cy Phi 0].
// Modes are kept in ascending order of lambda: the lowest n (default 2 rigid
// + 8 flexible = 10 modes, 20 states).
//
// Inputs are ordered [AMB currents (one per AMB), force inputs at the
// requested nodes]; outputs [sensors (one per AMB), monitored planes].
//
// The full-order model with gyroscopics, [q; q'] state, is for simulation at
// speed and for checking the reduction.
#pragma once

#include <vector>

#include "rt/core/types.hpp"
#include "numerics/model/fem.hpp"

namespace amb::model {

struct PlaneModelOptions {
  int n_modes = 10;              ///< rigid + flexible modes kept
  double rigid_zeta = 0.0;       ///< damping ratio of the (unstable) rigid modes
  double flexible_zeta = 0.005;  ///< modal damping ratio of the bending modes
  std::vector<int> force_nodes;  ///< extra force-disturbance inputs (nodes)
  Boundary boundary = Boundary::kAmbLevitated;
};

struct PlaneModel {
  StateSpace ss;        ///< states 2 n_modes, inputs n_amb + n_force, outputs n_amb + n_monitor
  Vec lambda;           ///< modal eigenvalues (rad/s)^2, signed
  Mat phi;              ///< x-plane mode shapes (2 n_nodes x n_modes), mass-normalised
  int n_current_inputs = 0;
  int n_sensor_outputs = 0;
};

/// The x-plane modal model (the y plane is identical for isotropic supports).
/// Throws ConfigError if n_modes is out of range or a force node is invalid.
PlaneModel plane_modal_model(const FemModel& model, const PlaneModelOptions& options = {});

/// Full-order first-order model at spin speed omega [rad/s]: inputs = AMB
/// currents [x..., y...] then x and y forces at each force node; outputs =
/// x and y at the sensors then at the monitored planes. Tabulated supports
/// are read at omega (the rotor speed).
StateSpace full_state_space(const FemModel& model, Boundary b, double omega_rad_s,
                            const std::vector<int>& force_nodes = {});

}  // namespace amb::model
