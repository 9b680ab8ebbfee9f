#include "rt/control/parallel.hpp"

#include <gtest/gtest.h>

namespace amb::control {
namespace {

PidConfig p_only(double kp, double ki, double u_lim) {
  PidConfig cfg;
  cfg.ts_s = 1e-4;
  for (auto& a : cfg.axis) {
    a.kp_A_per_m = kp;
    a.ki_A_per_m_s = ki;
    a.kd_A_s_per_m = 0.0;
    a.u_min_A = -u_lim;
    a.u_max_A = u_lim;
  }
  return cfg;
}

// One-state filter on axis 0 plus a direct feed-through of 0.1 on every axis:
//   x[k+1] = 0.5 x[k] + y0[k],  u_ss = [x; 0; 0; 0] + 0.1 y.
DiscreteStateSpace small_ss(double d) {
  DiscreteStateSpace ss;
  ss.A = Mat::Constant(1, 1, 0.5);
  ss.B = Mat::Zero(1, 4);
  ss.B(0, 0) = 1.0;
  ss.C = Mat::Zero(4, 1);
  ss.C(0, 0) = 1.0;
  ss.D = d * Mat::Identity(4, 4);
  ss.ts_s = 1e-4;
  return ss;
}

OutputLimits limits(double l) {
  OutputLimits o;
  o.u_min_A.setConstant(-l);
  o.u_max_A.setConstant(l);
  return o;
}

// Hand computation with kp = 2 A/m (P only), y = [0.01, 0.01, 0, 0] m:
//   axis 0: u_k = -2 y + x_k + 0.1 y with x_0 = 0, x_1 = 0.01, x_2 = 0.015
//           -> -0.019, -0.009, -0.004 A
//   axis 1: -2 y + 0.1 y = -0.019 A every tick.
// Tolerance 1e-15 A: a few roundings of O(1e-2) quantities.
TEST(Parallel, SumOfPidAndStateSpaceByHand) {
  const ParallelParams p = make_parallel_params(p_only(2.0, 0.0, 0.5), small_ss(0.1), limits(1.0));
  ParallelState s = make_parallel_state(p);
  const AxisVector y(0.01, 0.01, 0.0, 0.0);
  AxisVector u;
  const double axis0[3] = {-0.019, -0.009, -0.004};
  for (int k = 0; k < 3; ++k) {
    ASSERT_EQ(parallel_step(p, s, y, u), StepStatus::kOk);
    EXPECT_NEAR(u[0], axis0[k], 1e-15) << k;
    EXPECT_NEAR(u[1], -0.019, 1e-15);
    EXPECT_EQ(u[2], 0.0);
  }
}

TEST(Parallel, ChannelLimitAppliesToTheSum) {
  const ParallelParams p = make_parallel_params(p_only(2.0, 0.0, 0.5), small_ss(0.1), limits(0.015));
  ParallelState s = make_parallel_state(p);
  AxisVector u;
  EXPECT_EQ(parallel_step(p, s, AxisVector(0.01, 0.01, 0.0, 0.0), u), StepStatus::kSaturated);
  EXPECT_EQ(u[0], -0.015);  // -0.019 clipped
  EXPECT_EQ(u[1], -0.015);
}

// The state-space part alone drives the sum into the upper limit
// (u_ss = -100 * -0.01 = +1 A > 0.5 A). The error e = +0.01 m would push the
// integrator further up, so conditional integration keeps I = 0 even though
// the PID's own output is far from any limit.
TEST(Parallel, AntiWindupSeesTheSaturatedSum) {
  DiscreteStateSpace ss = small_ss(-100.0);
  ss.C.setZero();
  const ParallelParams p = make_parallel_params(p_only(0.0, 1e4, 0.5), ss, limits(0.5));
  ParallelState s = make_parallel_state(p);
  AxisVector u;
  for (int k = 0; k < 1000; ++k)
    EXPECT_EQ(parallel_step(p, s, AxisVector::Constant(-0.01), u), StepStatus::kSaturated);
  EXPECT_EQ(u[0], 0.5);
  for (int i = 0; i < kAxes; ++i) EXPECT_EQ(s.pid.axis[i].integral_A, 0.0);
}

TEST(Parallel, RejectsNonSquareOrWrongSampleTime) {
  DiscreteStateSpace ss = small_ss(0.1);
  ss.C = Mat::Zero(3, 1);
  ss.D = Mat::Zero(3, 4);
  EXPECT_THROW(make_parallel_params(p_only(1, 0, 1), ss, limits(1)), ConfigError);
  ss = small_ss(0.1);
  ss.ts_s = 1e-3;
  EXPECT_THROW(make_parallel_params(p_only(1, 0, 1), ss, limits(1)), ConfigError);
}

}  // namespace
}  // namespace amb::control
