// Test-double I/O backend: four independent 1-DOF rigid masses on magnetic
// bearings, linearised (negative stiffness), integrated exactly.
//
// Per axis:  m x'' = k_s x + k_i i + f_ext (- m g on the vertical axes 1, 3)
// With the current held constant over dt (zero-order hold, as the loop
// delivers it) and w = sqrt(k_s / m), a0 = (k_i i + f) / m, the exact solution
// of x'' = w^2 x + a0 is
//   x(dt) = cosh(w dt) x + sinh(w dt)/w v + (cosh(w dt) - 1)/w^2 a0
//   v(dt) = w sinh(w dt) x + cosh(w dt) v + sinh(w dt)/w a0.
// Unstable open loop (pole at +w), so levitation needs a working controller:
// it is a real plant, not a mock returning constants. The full flexible-rotor
// plant of rt/plant replaces it later.
#pragma once

#include <array>
#include <cmath>

#include "rt/loop/io_backend.hpp"

namespace amb::loop::testing {

struct MassParams {
  double mass_kg = 0.5;
  double ks_N_per_m = 2e4;    ///< negative (destabilising) stiffness
  double ki_N_per_A = 10.0;   ///< current gain
  double gravity_m_s2 = 9.81; ///< on axes 1 and 3 (bearing A y, bearing B y)
};

class LevitatedMass final : public IoBackend {
 public:
  explicit LevitatedMass(const MassParams& p = {}) : p_(p), w_(std::sqrt(p.ks_N_per_m / p.mass_kg)) {}

  StepStatus read_sensors(double t_s, SensorFrame& out) noexcept override {
    ++reads_;
    advance_to(t_s);
    last_read_t_s_ = t_s;
    if (fail_reads) return StepStatus::kIoError;
    for (std::size_t i = 0; i < kAxes; ++i) {
      out.displacement_m[i] = x_[i] + sensor_offset_m[i];
      out.current_A[i] = i_[i] + current_sense_offset_A[i];
    }
    for (std::size_t c = 0; c < 2; ++c) {
      out.monitored_m[c] = x_[c];                          // plane 0: bearing A
      out.monitored_m[2 + c] = 0.5 * (x_[c] + x_[2 + c]);  // plane 1: mid-span (rigid-body mean)
      out.monitored_m[4 + c] = x_[2 + c];                  // plane 2: bearing B
    }
    out.speed_rad_s = speed_rad_s_;
    return StepStatus::kOk;
  }

  StepStatus write_currents(double t_s, const CurrentFrame& in) noexcept override {
    ++writes_;
    advance_to(t_s);
    for (std::size_t k = 0; k < kAxes; ++k) i_[k] = in.current_A[k];
    speed_command_rad_s_ = in.speed_command_rad_s;
    speed_rad_s_ = in.speed_command_rad_s;  // ideal drive
    return StepStatus::kOk;
  }

  // --- test controls ---
  std::array<double, kAxes> external_force_N{};
  std::array<double, kAxes> sensor_offset_m{};
  std::array<double, kAxes> current_sense_offset_A{};
  bool fail_reads = false;
  bool stuck = false;  ///< the rotor does not move (jammed on its touchdown bearing)
  void set_position(int axis, double x_m) { x_[static_cast<std::size_t>(axis)] = x_m; }

  // --- observation ---
  [[nodiscard]] double x(int axis) const { return x_[static_cast<std::size_t>(axis)]; }
  [[nodiscard]] double current(int axis) const { return i_[static_cast<std::size_t>(axis)]; }
  [[nodiscard]] double time_s() const { return t_s_; }
  [[nodiscard]] double last_read_t_s() const { return last_read_t_s_; }
  [[nodiscard]] double speed_command() const { return speed_command_rad_s_; }
  [[nodiscard]] long reads() const { return reads_; }
  [[nodiscard]] long writes() const { return writes_; }
  [[nodiscard]] const MassParams& params() const { return p_; }

 private:
  void advance_to(double t_s) noexcept {
    const double dt = t_s - t_s_;
    if (dt <= 0.0) return;
    if (stuck) {
      t_s_ = t_s;
      return;
    }
    const double ch = std::cosh(w_ * dt), sh = std::sinh(w_ * dt);
    for (std::size_t k = 0; k < kAxes; ++k) {
      const double g = (k == 1 || k == 3) ? -p_.mass_kg * p_.gravity_m_s2 : 0.0;
      const double a0 = (p_.ki_N_per_A * i_[k] + external_force_N[k] + g) / p_.mass_kg;
      const double x = x_[k], v = v_[k];
      x_[k] = ch * x + sh / w_ * v + (ch - 1.0) / (w_ * w_) * a0;
      v_[k] = w_ * sh * x + ch * v + sh / w_ * a0;
    }
    t_s_ = t_s;
  }

  MassParams p_;
  double w_;
  double t_s_ = 0.0, last_read_t_s_ = -1.0;
  std::array<double, kAxes> x_{}, v_{}, i_{};
  double speed_rad_s_ = 0.0, speed_command_rad_s_ = 0.0;
  long reads_ = 0, writes_ = 0;
};

/// PID that levitates LevitatedMass with default MassParams at 10 kHz:
/// kp = 8000 A/m gives a net stiffness k_i kp - k_s = 6e4 N/m (82 um static
/// sag under gravity before the integral acts), kd = 17 A s/m about 0.5
/// damping, ki = 2.4e5 A/(m s); the closed-loop characteristic polynomial
/// 0.5 s^3 + 170 s^2 + 6e4 s + 2.4e6 passes Routh (170 * 6e4 > 0.5 * 2.4e6).
inline control::PidConfig levitation_pid_config(double kp = 8000.0, double kd = 17.0, double ki = 2.4e5,
                                                double limit_A = 2.5) {
  control::PidConfig cfg;
  cfg.ts_s = 1e-4;
  for (auto& a : cfg.axis) {
    a.kp_A_per_m = kp;
    a.ki_A_per_m_s = ki;
    a.kd_A_s_per_m = kd;
    a.derivative_cutoff_hz = 2000.0;
    a.u_min_A = -limit_A;
    a.u_max_A = limit_A;
  }
  return cfg;
}

}  // namespace amb::loop::testing
