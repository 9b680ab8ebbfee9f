#include "rt/control/controller.hpp"

#include <gtest/gtest.h>

namespace amb::control {
namespace {

PidConfig pid_cfg(double kp, double ki, double kd, double fc_hz, double lim) {
  PidConfig cfg;
  cfg.ts_s = 1e-4;
  for (auto& a : cfg.axis) {
    a.kp_A_per_m = kp;
    a.ki_A_per_m_s = ki;
    a.kd_A_s_per_m = kd;
    a.derivative_cutoff_hz = fc_hz;
    a.u_min_A = -lim;
    a.u_max_A = lim;
  }
  return cfg;
}

DiscreteStateSpace diag_ss(double a, double d) {
  DiscreteStateSpace ss;
  ss.A = a * Mat::Identity(4, 4);
  ss.B = Mat::Identity(4, 4);
  ss.C = Mat::Identity(4, 4);
  ss.D = d * Mat::Identity(4, 4);
  ss.ts_s = 1e-4;
  return ss;
}

OutputLimits lim(double l) {
  OutputLimits o;
  o.u_min_A.setConstant(-l);
  o.u_max_A.setConstant(l);
  return o;
}

// The first command of the new controller after carry_over() must be its own
// step from the carried PID state, written out by hand from the formulas in
// pid.hpp (not by calling the controller a second time):
//   e = -y,  v' = a' v_old + b' (y - y_prev_old),
//   u = kp' e + (I_old + ki' T e) - kd' v' + D' y   (SS state starts at 0).
TEST(Controller, CarryOverKeepsIntegratorAndGivesNewControllersOwnOutput) {
  Controller old_c = make_pid_controller(1, pid_cfg(3000.0, 6e4, 4.0, 2000.0, 3.0));
  AxisVector u;
  // Give the old controller a history: a slowly drifting displacement.
  for (int k = 0; k < 500; ++k) controller_step(old_c, AxisVector::Constant(-2e-6 * (1 + k % 7)), u);
  const PidAxisState held = old_c.state.parts.pid.axis[0];
  ASSERT_GT(std::abs(held.integral_A), 1e-3);  // a real integral to carry
  ASSERT_NE(held.rate_m_s, 0.0);

  Controller next = make_parallel_controller(2, pid_cfg(2500.0, 4e4, 5.0, 1500.0, 3.0), diag_ss(0.3, 50.0), lim(3.0));
  carry_over(old_c, next);
  const AxisVector y = AxisVector::Constant(-3e-6);
  ASSERT_EQ(controller_step(next, y, u), StepStatus::kOk);

  const double T = 1e-4, tau = 1.0 / (2.0 * kPi * 1500.0);
  const double a = tau / (tau + T), b = 1.0 / (tau + T);
  const double e = 3e-6;
  const double v = a * held.rate_m_s + b * (-3e-6 - held.y_prev_m);
  const double expected = 2500.0 * e + (held.integral_A + 4e4 * T * e) - 5.0 * v + 50.0 * (-3e-6);
  // Tolerance: terms are O(1e-2) A; 1e-14 A allows a few dozen roundings.
  EXPECT_NEAR(u[0], expected, 1e-14);
  // Without the carry-over the command would differ by the whole integral.
  Controller fresh = make_parallel_controller(3, pid_cfg(2500.0, 4e4, 5.0, 1500.0, 3.0), diag_ss(0.3, 50.0), lim(3.0));
  AxisVector u_fresh;
  controller_step(fresh, y, u_fresh);
  EXPECT_GT(std::abs(u[0] - u_fresh[0]), 0.5 * std::abs(held.integral_A));
}

TEST(Controller, CarryOverClipsIntegratorToNewLimitsAndResetsStateSpace) {
  Controller old_c = make_pid_controller(1, pid_cfg(0.0, 1e5, 0.0, 1000.0, 3.0));
  AxisVector u;
  for (int k = 0; k < 1000; ++k) controller_step(old_c, AxisVector::Constant(-1e-3), u);
  ASSERT_NEAR(old_c.state.parts.pid.axis[0].integral_A, 3.0, 1e-12);  // at its limit

  Controller next = make_parallel_controller(2, pid_cfg(0.0, 0.0, 0.0, 1000.0, 1.0), diag_ss(0.5, 0.0), lim(1.0));
  // dirty the new controller's SS state to see it reset
  controller_step(next, AxisVector::Constant(0.1), u);
  ASSERT_NE(next.state.parts.ss.x().norm(), 0.0);
  carry_over(old_c, next);
  EXPECT_EQ(next.state.parts.ss.x().norm(), 0.0);
  EXPECT_EQ(next.state.parts.pid.axis[2].integral_A, 1.0);
}

TEST(Controller, FromStateSpaceOnlyStartsPidFresh) {
  Controller ss_only = make_state_space_controller(5, diag_ss(0.5, 1.0), lim(2.0));
  Controller pid = make_pid_controller(6, pid_cfg(1.0, 1.0, 0.0, 1000.0, 2.0));
  pid.state.parts.pid.axis[0].integral_A = 0.7;
  carry_over(ss_only, pid);
  EXPECT_EQ(pid.state.parts.pid.axis[0].integral_A, 0.0);
  EXPECT_FALSE(pid.state.parts.pid.axis[0].primed);
}

TEST(Controller, StateSpaceOnlyIsClippedToItsLimits) {
  Controller c = make_state_space_controller(7, diag_ss(0.0, 100.0), lim(0.5));
  AxisVector u;
  EXPECT_EQ(controller_step(c, AxisVector(0.001, -0.001, 0.01, 0.0), u), StepStatus::kSaturated);
  EXPECT_NEAR(u[0], 0.1, 1e-15);
  EXPECT_NEAR(u[1], -0.1, 1e-15);
  EXPECT_EQ(u[2], 0.5);  // 1 A asked
  EXPECT_EQ(u[3], 0.0);
  EXPECT_EQ(c.kind(), ControllerKind::kStateSpace);
  EXPECT_EQ(c.id(), 7u);
}

}  // namespace
}  // namespace amb::control
