// What the loop exchanges with the rig once per tick, and the backend seam.
//
// A backend is either the simulated plant (rt/plant via rt/io) or external
// hardware (ADC/DAC over UDP). The loop sees only this interface: read the
// sensor frame at the tick time, write the current frame. It is a virtual
// interface -- not a template parameter -- because the backend is chosen at
// daemon start from configuration (sim or hardware) and one indirect call per
// tick costs nanoseconds. Both methods are noexcept and must not allocate,
// lock or block beyond the hardware's own transfer time; errors come back as
// StepStatus::kIoError and the loop trips.
//
// Timing convention (one code path for both clocks): the loop passes the
// scheduled tick time t = k T, not the wall-clock wake time. read_sensors(t)
// samples the rig at t; write_currents(t, u) applies u from t on, held until
// the next write (zero-order hold). A simulated backend integrates its plant
// from its previous read to t with the held currents; that covers skipped
// ticks after an overrun too. So a run under the virtual clock and a run
// under the real-time clock see the same physics.
#pragma once

#include <array>
#include <cstdint>

#include "rt/control/controller.hpp"
#include "rt/control/step_status.hpp"

namespace amb::loop {

using control::kAxes;
using control::StepStatus;

/// Monitored planes: bearing A, mid-span disk, bearing B (the paper's
/// mass 1, 2, 3), each with x and y.
inline constexpr int kMonitoredPlanes = 3;
inline constexpr int kMonitoredChannels = 2 * kMonitoredPlanes;

/// Sampled at the tick time. Channel order of displacement_m / current_A:
/// bearing A x, bearing A y, bearing B x, bearing B y.
struct SensorFrame {
  std::array<double, kAxes> displacement_m{};        ///< bearing sensors (controller input)
  std::array<double, kMonitoredChannels> monitored_m{};  ///< plane 0 x,y, plane 1 x,y, plane 2 x,y; NaN = not measured
  std::array<double, kAxes> current_A{};             ///< measured coil currents (amplifier feedback)
  double speed_rad_s = 0.0;                          ///< shaft speed
};

/// Applied from the tick time on (zero-order hold).
struct CurrentFrame {
  std::array<double, kAxes> current_A{};  ///< control current per axis
  double speed_command_rad_s = 0.0;       ///< drive motor set-point
};

class IoBackend {
 public:
  virtual ~IoBackend() = default;
  /// Fill `out` with the rig's state at `t_s`.
  virtual StepStatus read_sensors(double t_s, SensorFrame& out) noexcept = 0;
  /// Apply `in` from `t_s` until the next call.
  virtual StepStatus write_currents(double t_s, const CurrentFrame& in) noexcept = 0;

 protected:
  IoBackend() = default;
  IoBackend(const IoBackend&) = default;
  IoBackend& operator=(const IoBackend&) = default;
};

}  // namespace amb::loop
