// PID realization against its difference equations and transfer function.
#include "numerics/design/pid.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "rt/core/error.hpp"
#include "numerics/design/interconnect.hpp"

namespace amb::design {
namespace {

TEST(Pid, RealizationMatchesDifferenceEquations) {
  for (auto disc : {DerivativeDiscretization::kBackwardEuler, DerivativeDiscretization::kTustin}) {
    PidAxis p;
    p.kp = 2.0; p.ki = 30.0; p.kd = 0.01; p.derivative_cutoff_hz = 800; p.ts_s = 1e-4;
    p.derivative = disc;
    const auto s = pid_realization(p);
    ASSERT_EQ(s.A.rows(), 2);
    const double T = p.ts_s, wf = 2 * kPi * p.derivative_cutoff_hz;
    const double alpha = disc == DerivativeDiscretization::kBackwardEuler ? 1 / (1 + T * wf)
                                                                         : (2 - T * wf) / (2 + T * wf);
    const double beta = disc == DerivativeDiscretization::kBackwardEuler ? wf / (1 + T * wf)
                                                                        : 2 * wf / (2 + T * wf);
    // simulate both on a deterministic input
    Vec x = Vec::Zero(2);
    double I = 0, dprev = 0, eprev = 0;
    for (int k = 0; k < 200; ++k) {
      const double e = std::sin(0.07 * k) + (k > 50 ? 0.5 : 0.0);
      const double u_ss = (s.C * x + s.D * Vec::Constant(1, e))(0);
      x = s.A * x + s.B * e;
      I += T * e;
      const double d = alpha * dprev + beta * (e - eprev);
      const double u_ref = p.kp * e + p.ki * I + p.kd * d;
      dprev = d;
      eprev = e;
      EXPECT_NEAR(u_ss, u_ref, 1e-12 * (1 + std::abs(u_ref)));
    }
  }
}

TEST(Pid, TransferFunctionClosedForm) {
  // Backward Euler: C(z) = kp + ki T z/(z-1) + kd wf (z-1)/((1+T wf) z - 1).
  PidAxis p;
  p.kp = 1.5; p.ki = 10; p.kd = 0.002; p.derivative_cutoff_hz = 500; p.ts_s = 2e-4;
  p.derivative = DerivativeDiscretization::kBackwardEuler;
  const auto s = pid_realization(p);
  const double T = p.ts_s, wf = 2 * kPi * 500;
  HessenbergEvaluator ev(s.A, s.B, s.C, s.D);
  for (double w : {5.0, 300.0, 9000.0}) {
    const cdouble z = std::polar(1.0, w * T);
    const cdouble ref = p.kp + p.ki * T * z / (z - 1.0) + p.kd * wf * (z - 1.0) / ((1 + T * wf) * z - 1.0);
    EXPECT_LE(std::abs(ev.at(z)(0, 0) - ref), 1e-12 * std::abs(ref));
  }
}

TEST(Pid, ValidationAndMimo) {
  PidAxis p;
  p.kp = 1;
  p.ts_s = -1;
  try {
    pid_realization(p);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/ts_s");
  }
  PidAxis a, b;
  a.kp = 1; a.ki = 1; b.kp = 2; b.kd = 0.001;
  const auto m = pid_realization(std::vector<PidAxis>{a, b});
  EXPECT_EQ(m.B.cols(), 2);
  EXPECT_EQ(m.A.rows(), 2);  // one integrator + one derivative state
  b.derivative_cutoff_hz = 6000;  // above Nyquist of 1e-4 s
  try {
    pid_realization(std::vector<PidAxis>{a, b});
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/1/derivative_cutoff_hz");
  }
}

}  // namespace
}  // namespace amb::design
