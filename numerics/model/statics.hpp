// Static analysis: the rotor's deflection under gravity and static point
// loads, on bearings or levitated by its AMBs, and the AMBs' operating point.
//
// Loads. Gravity acts on every mass of the model as F = M a_g, with a_g the
// rigid translation of the acceleration (g_x on every x DOF, g_y on every y
// DOF, zero slopes): the consistent mass matrix reproduces a rigid
// translation exactly, so this is the consistent load of the distributed
// weight (rho A g per length, sleeves included: w L/2 and w L^2/12 per
// element end) plus the disks' and point masses' weights at their nodes.
// Point loads act through FemModel::load_point (exact for static loads
// between nodes).
//
// Supports. On bearings (Boundary::kSupported: coupling, bearings, AMBs as
// their equivalent springs), K q = F. Levitated (kAmbLevitated), an AMB
// under a controller with integral action holds its setpoint whatever the
// load: the static problem is the structure (shaft + coupling + bearings)
// with the AMB planes held at zero and the AMB forces unknown,
//   [K_s  -B] [q]   [F]
//   [S     0] [f] = [0],
// B the unit forces at the actuator nodes, S the displacement at the
// setpoint planes (the actuators: the rotor centred in the magnet gaps, the
// biased point; or the sensors: what the controller actually zeroes).
//
// Operating point. Each AMB axis then carries f (N, on the rotor) at its
// actuator displacement x. With a magnet geometry the static current is the
// magnet law's i with f(x, i) = f (model::current_for_force) and kx, ki are
// the law's derivatives there (model::linearise_at); with explicit kx and ki
// only, the linear law f = kx x + ki i gives i = (f - kx x)/ki and kx, ki
// stay. A free-free rotor has no static equilibrium (ConfigError).
#pragma once

#include <string>
#include <vector>

#include "numerics/model/fem.hpp"
#include "numerics/model/rotor.hpp"

namespace amb::model {

struct StaticLoad {
  double position_m = 0.0;
  double fx_n = 0.0, fy_n = 0.0;
};

enum class AmbSetpoint { kActuator, kSensor };

struct StaticOptions {
  Boundary boundary = Boundary::kSupported;
  double gravity_x_m_s2 = 0.0;
  double gravity_y_m_s2 = -9.80665;  ///< y up: gravity along -y
  std::vector<StaticLoad> loads;
  AmbSetpoint setpoint = AmbSetpoint::kActuator;  ///< kAmbLevitated only
};

/// One AMB axis at its static operating point.
struct AmbAxisPoint {
  double force_n = 0.0;         ///< force the AMB exerts on the rotor
  double displacement_m = 0.0;  ///< at the actuator plane
  double current_a = 0.0;       ///< static control current (on top of the bias)
  double kx_n_m = 0.0, ki_n_a = 0.0;  ///< linearised there
};

struct AmbStaticPoint {
  AmbAxisPoint x, y;
  bool magnet_law = false;  ///< false: explicit kx/ki, linear law
  double bias_current_a = 0.0;
};

struct StaticResult {
  Vec q;                 ///< n_dof static displacement
  Vec load;              ///< n_dof consistent load (gravity + point loads)
  double weight_x_n = 0.0, weight_y_n = 0.0;  ///< total gravity force
  std::vector<LoadPoint> load_points;         ///< where each point load acted
  std::vector<AmbStaticPoint> ambs;           ///< kAmbLevitated: per AMB
};

/// Static deflection. ConfigError("/boundary") for free-free, ("/loads/<i>/position_m")
/// for a load off the shaft; NumericError when the structure is singular
/// (e.g. supported with no support) or a magnet cannot carry its load.
StaticResult static_deflection(const RotorDescription& rotor, const FemModel& model, const StaticOptions& options);

}  // namespace amb::model
