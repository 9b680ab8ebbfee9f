// What the two plant engines (linear_plant.hpp, nonlinear_plant.hpp) derive
// alike from a modal system and the plant options: where each state lives,
// the force shapes of the disturbances and of the unbalance, and the
// bookkeeping every tick does (the input check, the rotor angle, the head of
// the output).
//
// Why one home: the ZOH engine is checked against the CVODE engine state for
// state (set_modal_state, the same inputs), so the two must agree on the state
// layout, on which disturbances are steps and which sines (in the order
// given), and on how the rotor angle turns. Written once, they cannot drift
// apart.
//
// State layout, for n modal coordinates and nc channels:
//   x = [r (n); r' (n); coil currents (nc, amplifier lag only);
//        sensor-lag outputs (nc, sensor lag only)].
#pragma once

#include <cmath>
#include <vector>

#include "rt/plant/plant_types.hpp"

namespace amb::plant {

struct PlantLayout {
  int n = 0;                  ///< modal coordinates
  int nc = 0;                 ///< actuator (= sensor) channels
  int nm = 0;                 ///< monitored outputs
  bool amplifier_lag = false; ///< coil currents are states (amplifier_bandwidth_hz > 0)
  bool sensor_lag = false;    ///< sensor outputs are states (sensor_bandwidth_hz > 0)
  bool split_delay = false;   ///< a fractional input delay splits the tick in two holds
  int coil_offset = 0;        ///< index of the first coil-current state (2 n)
  int sensor_offset = 0;      ///< index of the first sensor-lag state
  int n_states = 0;

  /// Rows of the output map: sensors, actuators, monitored (2 nc + nm).
  [[nodiscard]] int n_outputs() const noexcept { return 2 * nc + nm; }
};

/// Validates the system and the options (ConfigError, see validate()) and
/// lays the state out.
PlantLayout plant_layout(const ModalSystem& sys, const PlantOptions& options);

/// Sorts the disturbances into steps and sines, each list in the order given.
void split_disturbances(const std::vector<ForceDisturbance>& disturbances, std::vector<ForceDisturbance>& steps,
                        std::vector<ForceDisturbance>& sines);

/// The column of a unit force at the disturbance's node along its axis:
/// force_x or force_y (the modal system's, or its residual's) at d.node.
Vec force_shape(const Mat& force_x, const Mat& force_y, const ForceDisturbance& d);

/// q = sum m e e^{i phi} (f_x - i f_y) over the unbalances, so that the
/// unbalance force is Omega^2 Re{q e^{i theta}} (rows as force_x).
CVec unbalance_shape(const Mat& force_x, const Mat& force_y, const std::vector<model::Unbalance>& unbalance);

/// sqrt(|K_jj / M_jj|): the frequency of modal coordinate j [rad/s].
double modal_frequency_rad_s(const ModalSystem& sys, int j);
/// The largest modal frequency, at least 1 rad/s.
double max_modal_frequency_rad_s(const ModalSystem& sys);

/// True when both speeds and the current commands of the first n_channels
/// channels (both halves of a split hold) are finite.
[[nodiscard]] inline bool inputs_finite(const PlantInput& in, int n_channels) noexcept {
  bool finite = std::isfinite(in.speed_start_rad_s) && std::isfinite(in.speed_end_rad_s);
  for (int c = 0; c < n_channels; ++c)
    finite = finite && std::isfinite(in.current_A[static_cast<size_t>(c)]) &&
             std::isfinite(in.previous_current_A[static_cast<size_t>(c)]);
  return finite;
}

/// The rotor angle after one tick at the mid-tick speed (exact for a linear
/// speed ramp), kept in [0, 2 pi).
[[nodiscard]] inline double advance_rotor_angle(double theta_rad, double omega_mid_rad_s, double ts_s) noexcept {
  double theta = std::fmod(theta_rad + omega_mid_rad_s * ts_s, 2 * kPi);
  if (theta < 0) theta += 2 * kPi;
  return theta;
}

/// The head of an output: time, speed and angle; every channel zero (the
/// engine fills the channels it has).
inline void begin_output(PlantOutput& out, double t_s, double speed_rad_s, double rotor_angle_rad) noexcept {
  out.t_s = t_s;
  out.speed_rad_s = speed_rad_s;
  out.rotor_angle_rad = rotor_angle_rad;
  out.sensor_m.fill(0.0);
  out.actuator_m.fill(0.0);
  out.coil_current_A.fill(0.0);
  out.monitored_m.fill(0.0);
}

}  // namespace amb::plant
