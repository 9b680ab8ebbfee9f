#include "rt/control/pid.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace amb::control {
namespace {

// Gains chosen so the discrete coefficients are round numbers:
// T = 1 ms, tau = 1 ms (f_c = 1/(2 pi 1e-3) Hz) -> a = 0.5, b = 500 1/s,
// ki T = 0.1 A/m.
PidConfig round_number_config() {
  PidConfig cfg;
  cfg.ts_s = 1e-3;
  for (auto& a : cfg.axis) {
    a.kp_A_per_m = 2.0;
    a.ki_A_per_m_s = 100.0;
    a.kd_A_s_per_m = 0.01;
    a.derivative_cutoff_hz = 1.0 / (2.0 * kPi * 1e-3);
    a.u_min_A = -1.0;
    a.u_max_A = 1.0;
  }
  return cfg;
}

TEST(Pid, CoefficientsFromGains) {
  const PidParams p = make_pid_params(round_number_config());
  EXPECT_NEAR(p.axis[0].rate_a, 0.5, 1e-15);
  EXPECT_NEAR(p.axis[0].rate_b, 500.0, 1e-10);
  EXPECT_NEAR(p.axis[0].ki_ts, 0.1, 1e-16);
}

// Step of the measurement from 0 to -1 mm after one sample at 0 (e = +1 mm).
// Hand derivation, k >= 1 samples after the step:
//   p = kp e = 2e-3 A
//   I_k = k ki T e = k * 1e-4 A
//   v_1 = b (y_1 - y_0) = 500 * (-1e-3) = -0.5 m/s, v_k = 0.5^(k-1) v_1
//   d_k = -kd v_k = 5e-3 * 0.5^(k-1) A
// so u_1 = 7.1e-3, u_2 = 4.7e-3, u_3 = 3.55e-3 A, and in general
//   u_k = 2e-3 + 1e-4 k + 5e-3 0.5^(k-1).
// Tolerance 1e-15 A: every quantity is O(1e-2) A, where a double ulp is ~2e-18,
// and the integrator accumulates at most ~50 roundings over the 40 samples.
TEST(Pid, StepResponseMatchesHandComputation) {
  const PidParams p = make_pid_params(round_number_config());
  PidState s;
  AxisVector y = AxisVector::Zero(), u;
  ASSERT_EQ(pid_step(p, s, y, u), StepStatus::kOk);
  EXPECT_EQ(u, AxisVector::Zero());

  y.setConstant(-1e-3);
  const double literal[3] = {7.1e-3, 4.7e-3, 3.55e-3};
  for (int k = 1; k <= 40; ++k) {
    ASSERT_EQ(pid_step(p, s, y, u), StepStatus::kOk);
    const double expected = 2e-3 + 1e-4 * k + 5e-3 * std::pow(0.5, k - 1);
    for (int i = 0; i < kAxes; ++i) EXPECT_NEAR(u[i], expected, 1e-15) << "k=" << k << " axis " << i;
    if (k <= 3) {
      EXPECT_NEAR(u[0], literal[k - 1], 1e-15);
    }
  }
  EXPECT_NEAR(s.axis[0].integral_A, 40 * 1e-4, 1e-15);
}

TEST(Pid, AxesAreIndependent) {
  PidConfig cfg = round_number_config();
  cfg.axis[2].kp_A_per_m = 0.0;
  cfg.axis[2].ki_A_per_m_s = 0.0;
  cfg.axis[2].kd_A_s_per_m = 0.0;
  const PidParams p = make_pid_params(cfg);
  PidState s;
  AxisVector y(1e-4, -2e-4, 5e-3, 0.0), u;
  pid_step(p, s, y, u);  // first sample: no derivative kick, I = ki T e
  EXPECT_NEAR(u[0], -2.0 * 1e-4 - 0.1 * 1e-4, 1e-17);
  EXPECT_NEAR(u[1], 2.0 * 2e-4 + 0.1 * 2e-4, 1e-17);
  EXPECT_EQ(u[2], 0.0);
  EXPECT_EQ(u[3], 0.0);
}

// kp = 2, ki T = 1 (ki = 1000 with T = 1 ms), kd = 0, limits +-0.5 A, e = 0.1 m.
// Hand trace: u = 0.2 + I, I grows 0.1 per tick: u = 0.3, 0.4, 0.5 (I = 0.3);
// the 4th candidate 0.6 exceeds 0.5 with a positive increment, so I freezes at
// 0.3 for as long as the error persists. When e flips to -0.1 the first output
// is -0.2 + 0.3 - 0.1 = 0.0 A: out of saturation at once. A plain integrator
// (no anti-windup) would hold I = 0.5 (its clamp) and give +0.2 A instead.
TEST(Pid, ConditionalIntegrationFreezesIntegratorInSaturation) {
  PidConfig cfg = round_number_config();
  for (auto& a : cfg.axis) {
    a.kp_A_per_m = 2.0;
    a.ki_A_per_m_s = 1000.0;
    a.kd_A_s_per_m = 0.0;
    a.u_min_A = -0.5;
    a.u_max_A = 0.5;
  }
  const PidParams p = make_pid_params(cfg);
  PidState s;
  AxisVector y = AxisVector::Constant(-0.1), u;
  const double expected_u[3] = {0.3, 0.4, 0.5};
  for (int k = 0; k < 3; ++k) {
    pid_step(p, s, y, u);
    EXPECT_NEAR(u[0], expected_u[k], 1e-12);
  }
  for (int k = 0; k < 200; ++k) {
    EXPECT_EQ(pid_step(p, s, y, u), StepStatus::kSaturated);
    EXPECT_EQ(u[0], 0.5);
    EXPECT_NEAR(s.axis[0].integral_A, 0.3, 1e-12);
  }
  y.setConstant(0.1);
  EXPECT_EQ(pid_step(p, s, y, u), StepStatus::kOk);
  EXPECT_NEAR(u[0], 0.0, 1e-12);
  EXPECT_NEAR(s.axis[0].integral_A, 0.2, 1e-12);

  // Mirror image at the lower limit.
  PidState s2;
  y.setConstant(0.1);
  for (int k = 0; k < 100; ++k) pid_step(p, s2, y, u);
  EXPECT_EQ(u[1], -0.5);
  EXPECT_NEAR(s2.axis[1].integral_A, -0.3, 1e-12);
}

// With an offset that alone saturates the output high, a negative error must
// still integrate (it pulls the output back towards the range).
TEST(Pid, IntegratesWhenThatLeavesSaturation) {
  PidAxisParams p;
  p.kp = 0.0;
  p.ki_ts = 1.0;
  p.rate_a = 0.5;
  p.rate_b = 500.0;
  p.u_min_A = -1.0;
  p.u_max_A = 1.0;
  PidAxisState s;
  double u = 0.0;
  EXPECT_TRUE(pid_axis_step(p, s, /*y=*/0.1, /*offset=*/3.0, -1.0, 1.0, u));
  EXPECT_EQ(u, 1.0);
  EXPECT_NEAR(s.integral_A, -0.1, 1e-15);
  // ... whereas a positive error in the same situation freezes it.
  PidAxisState s2;
  EXPECT_TRUE(pid_axis_step(p, s2, -0.1, 3.0, -1.0, 1.0, u));
  EXPECT_EQ(s2.integral_A, 0.0);
}

TEST(Pid, OutputLimitClipsAndReportsSaturation) {
  PidConfig cfg = round_number_config();
  cfg.axis[1].u_min_A = -0.25;
  cfg.axis[1].u_max_A = 0.75;
  for (auto& a : cfg.axis) {
    a.ki_A_per_m_s = 0.0;
    a.kd_A_s_per_m = 0.0;
    a.kp_A_per_m = 1000.0;
  }
  const PidParams p = make_pid_params(cfg);
  PidState s;
  AxisVector u;
  EXPECT_EQ(pid_step(p, s, AxisVector::Constant(-1e-4), u), StepStatus::kOk);
  EXPECT_NEAR(u[1], 0.1, 1e-15);
  EXPECT_EQ(pid_step(p, s, AxisVector::Constant(-1e-2), u), StepStatus::kSaturated);  // 10 A asked
  EXPECT_EQ(u[0], 1.0);
  EXPECT_EQ(u[1], 0.75);
  EXPECT_EQ(pid_step(p, s, AxisVector::Constant(1e-2), u), StepStatus::kSaturated);
  EXPECT_EQ(u[0], -1.0);
  EXPECT_EQ(u[1], -0.25);
}

TEST(Pid, NonFiniteInputZeroesOutputAndKeepsState) {
  const PidParams p = make_pid_params(round_number_config());
  PidState s;
  AxisVector u;
  pid_step(p, s, AxisVector::Constant(-1e-3), u);
  const PidState before = s;
  AxisVector y = AxisVector::Constant(-1e-3);
  y[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(pid_step(p, s, y, u), StepStatus::kNonFinite);
  EXPECT_EQ(u, AxisVector::Zero());
  for (int i = 0; i < kAxes; ++i) {
    EXPECT_EQ(s.axis[i].integral_A, before.axis[i].integral_A);
    EXPECT_EQ(s.axis[i].y_prev_m, before.axis[i].y_prev_m);
  }
}

TEST(Pid, RejectsBadConfigurationWithFieldPath) {
  PidConfig cfg = round_number_config();
  cfg.axis[2].kd_A_s_per_m = -1.0;
  try {
    make_pid_params(cfg);
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/axis/2/kd_A_s_per_m");
  }
  cfg = round_number_config();
  cfg.axis[0].u_min_A = 2.0;
  EXPECT_THROW(make_pid_params(cfg), ConfigError);
  cfg = round_number_config();
  cfg.ts_s = 0.0;
  EXPECT_THROW(make_pid_params(cfg), ConfigError);
}

}  // namespace
}  // namespace amb::control
