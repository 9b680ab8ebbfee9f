// A rig small enough to reason about by hand: four independent 1-DOF rigid
// masses on linearised magnetic bearings, one per bearing axis, integrated
// exactly with the held current. The stand-alone rig peer (amb_rig_peer)
// simulates it, and the loop's and the UDP backend's tests run against it.
//
// Per axis:  m x'' = k_s x + k_i i + f_ext (- m g on the vertical axes 1 and 3).
// With the current held over dt (zero-order hold, as the loop delivers it),
// w = sqrt(k_s / m) and a0 = (k_i i + f_ext + f_g) / m, the exact solution of
// x'' = w^2 x + a0 is
//   x(dt) = cosh(w dt) x + sinh(w dt)/w v + (cosh(w dt) - 1)/w^2 a0
//   v(dt) = w sinh(w dt) x + cosh(w dt) v + sinh(w dt)/w a0.
// Open loop it is unstable (pole at +w = 200 1/s with the defaults), so
// levitation needs a working controller: it is a real plant, not a mock
// returning constants, and a levitated rotor over UDP proves that samples and
// currents really travel both ways every tick.
//
// Disturbances and faults (external forces, sensor and current-sense offsets,
// a dead link, a jammed rotor) are plain members, set between calls by whoever
// owns the rig's thread: they are how the tests provoke the loop's interlocks,
// and they stay zero (off) in the peer. The counters and the last read time
// let a test check the call sequence the loop made.
#pragma once

#include <array>
#include <cmath>

#include "rt/loop/io_backend.hpp"

namespace amb::io {

struct PointMassRigParams {
  double mass_kg = 0.5;
  double ks_N_per_m = 2e4;     ///< negative (destabilising) stiffness, > 0
  double ki_N_per_A = 10.0;    ///< current gain
  double gravity_m_s2 = 9.81;  ///< on axes 1 and 3 (bearing A y, bearing B y)
};

class PointMassRig final : public loop::IoBackend {
 public:
  explicit PointMassRig(const PointMassRigParams& p = {}) : p_(p), w_(std::sqrt(p.ks_N_per_m / p.mass_kg)) {}

  loop::StepStatus read_sensors(double t_s, loop::SensorFrame& out) noexcept override {
    ++reads_;
    advance_to(t_s);
    last_read_t_s_ = t_s;
    if (fail_reads) return loop::StepStatus::kIoError;
    for (std::size_t k = 0; k < loop::kAxes; ++k) {
      out.displacement_m[k] = x_[k] + sensor_offset_m[k];
      out.current_A[k] = i_[k] + current_sense_offset_A[k];
    }
    for (std::size_t c = 0; c < 2; ++c) {
      out.monitored_m[c] = x_[c];                          // plane 0: bearing A
      out.monitored_m[2 + c] = 0.5 * (x_[c] + x_[2 + c]);  // plane 1: mid-span (rigid-body mean)
      out.monitored_m[4 + c] = x_[2 + c];                  // plane 2: bearing B
    }
    out.speed_rad_s = speed_rad_s_;
    return loop::StepStatus::kOk;
  }

  loop::StepStatus write_currents(double t_s, const loop::CurrentFrame& in) noexcept override {
    ++writes_;
    advance_to(t_s);
    for (std::size_t k = 0; k < loop::kAxes; ++k) i_[k] = in.current_A[k];
    speed_command_rad_s_ = in.speed_command_rad_s;
    speed_rad_s_ = in.speed_command_rad_s;  // ideal drive
    return loop::StepStatus::kOk;
  }

  // --- disturbances and faults (zero / off by default) ---
  std::array<double, loop::kAxes> external_force_N{};        ///< added to each axis's force
  std::array<double, loop::kAxes> sensor_offset_m{};         ///< added to each displacement reading
  std::array<double, loop::kAxes> current_sense_offset_A{};  ///< added to each coil-current reading
  bool fail_reads = false;  ///< read_sensors() fails (kIoError): a dead sensor link
  bool stuck = false;       ///< the rotor does not move (jammed on its touchdown bearing)
  void set_position(int axis, double x_m) { x_[static_cast<std::size_t>(axis)] = x_m; }

  // --- observation ---
  [[nodiscard]] double x(int axis) const { return x_[static_cast<std::size_t>(axis)]; }
  [[nodiscard]] double current(int axis) const { return i_[static_cast<std::size_t>(axis)]; }
  [[nodiscard]] double time_s() const { return t_s_; }
  [[nodiscard]] double last_read_t_s() const { return last_read_t_s_; }  ///< -1 before the first read
  [[nodiscard]] double speed_command() const { return speed_command_rad_s_; }
  [[nodiscard]] long reads() const { return reads_; }
  [[nodiscard]] long writes() const { return writes_; }
  [[nodiscard]] const PointMassRigParams& params() const { return p_; }

 private:
  void advance_to(double t_s) noexcept {
    const double dt = t_s - t_s_;
    if (dt <= 0.0) return;
    if (stuck) {
      t_s_ = t_s;
      return;
    }
    const double ch = std::cosh(w_ * dt), sh = std::sinh(w_ * dt);
    for (std::size_t k = 0; k < loop::kAxes; ++k) {
      const double g = (k == 1 || k == 3) ? -p_.mass_kg * p_.gravity_m_s2 : 0.0;
      const double a0 = (p_.ki_N_per_A * i_[k] + external_force_N[k] + g) / p_.mass_kg;
      const double x = x_[k], v = v_[k];
      x_[k] = ch * x + sh / w_ * v + (ch - 1.0) / (w_ * w_) * a0;
      v_[k] = w_ * sh * x + ch * v + sh / w_ * a0;
    }
    t_s_ = t_s;
  }

  PointMassRigParams p_;
  double w_;
  double t_s_ = 0.0, last_read_t_s_ = -1.0;
  std::array<double, loop::kAxes> x_{}, v_{}, i_{};
  double speed_rad_s_ = 0.0, speed_command_rad_s_ = 0.0;
  long reads_ = 0, writes_ = 0;
};

}  // namespace amb::io
