// What both plant engines take per tick and give back, and the options they
// share.
//
// One tick is the interval [t_k, t_k + T). Inside it:
//  - the current command is held (the DAC's zero-order hold), except that a
//    transport delay whose fractional part is f T switches it at t_k + f T:
//    the command in force on [t_k, t_k + f T) is `previous_current_A`, on
//    [t_k + f T, t_k + T) `current_A` (the integer part of the delay is a ring
//    buffer of held commands in rt/plant/sensor_actuator.hpp, which hands the
//    engine these two values);
//  - the spin speed moves linearly from speed_start to speed_end (a run-up),
//    and the rotor angle theta = integral of Omega, theta(0) = 0, is integrated
//    exactly for that linear profile;
//  - the unbalance forces turn with the rotor: at a node with m e and phase
//    phi, Fx = m e Omega^2 cos(theta + phi), Fy = m e Omega^2 sin(theta + phi)
//    (the convention of amb::model::unbalance_response: F_y = -i F_x);
//  - force disturbances at a node and axis: a step F (on from t_on) or a sine
//    F cos(2 pi f t + phi) (on from t_on); both switch on at the first tick
//    boundary t_k >= t_on.
// Optional first-order amplifier (current command -> coil current) and
// first-order sensor dynamics are part of the integrated state, so the hold,
// the delay split and the lags are all integrated exactly together.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "rt/control/step_status.hpp"
#include "numerics/model/analysis.hpp"
#include "rt/plant/modal_system.hpp"

namespace amb::plant {

using control::StepStatus;

enum class Axis : std::uint8_t { kX, kY };

struct ForceDisturbance {
  enum class Kind : std::uint8_t { kStep, kSine } kind = Kind::kStep;
  int node = 0;
  Axis axis = Axis::kX;
  double amplitude_n = 0.0;
  double frequency_hz = 0.0;  ///< sine only
  double phase_rad = 0.0;     ///< sine only: F cos(2 pi f t + phase)
  double t_on_s = 0.0;        ///< active for tick times t_k >= t_on
};

/// How the linear engine uses its speed table (rt/plant/linear_plant.hpp).
enum class SpeedLookup : std::uint8_t {
  kNearest,  ///< matrices of the nearest grid speed (one product per tick)
  kLinear,   ///< linear interpolation between the two neighbouring grid speeds (two products)
};

struct PlantOptions {
  double ts_s = 1e-4;        ///< sample time (10 kHz)
  double cutoff_hz = 2000.0; ///< rotor systems: planar modes below this are kept
  // Speed table of the linear engine (the nonlinear one uses Omega(t) exactly).
  double max_speed_rpm = 10500.0;
  double speed_resolution_rpm = 25.0;
  SpeedLookup lookup = SpeedLookup::kLinear;
  /// First-order lags, -3 dB frequency; 0 = ideal (no state).
  double amplifier_bandwidth_hz = 0.0;
  double sensor_bandwidth_hz = 0.0;
  /// Fractional part f of the transport delay, in samples, 0 <= f < 1.
  double input_delay_fraction = 0.0;
  std::vector<model::Unbalance> unbalance;   ///< node = index into the system's nodes
  std::vector<ForceDisturbance> disturbances;
};

/// Throws ConfigError with the offending field ("/ts_s", "/unbalance/0/node",
/// "/disturbances/2/frequency_hz", ...).
void validate(const PlantOptions& options, const ModalSystem& sys);

/// Per-tick input. Unused channels (beyond the system's) are ignored.
struct PlantInput {
  std::array<double, kMaxChannels> current_A{};           ///< command in force on [t_k + fT, t_k + T)
  std::array<double, kMaxChannels> previous_current_A{};  ///< command in force on [t_k, t_k + fT)
  double speed_start_rad_s = 0.0;  ///< Omega(t_k)
  double speed_end_rad_s = 0.0;    ///< Omega(t_k + T)
};

/// The rig at the current tick time t_k (after k steps).
struct PlantOutput {
  double t_s = 0.0;
  double speed_rad_s = 0.0;
  double rotor_angle_rad = 0.0;                         ///< theta mod 2 pi
  std::array<double, kMaxChannels> sensor_m{};          ///< after the sensor lag
  std::array<double, kMaxChannels> actuator_m{};        ///< displacement at the actuators
  std::array<double, kMaxChannels> coil_current_A{};    ///< after the amplifier lag
  std::array<double, kMaxMonitored> monitored_m{};      ///< plane 0 x, 0 y, 1 x, ...
};

}  // namespace amb::plant
