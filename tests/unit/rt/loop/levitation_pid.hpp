// The PID the loop's and the UDP backend's tests levitate the shipped point-mass
// rig (rt/io/point_mass_rig.hpp) with.
#pragma once

#include "rt/control/pid.hpp"

namespace amb::loop::testing {

/// PID that levitates io::PointMassRig with its default parameters at 10 kHz:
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
