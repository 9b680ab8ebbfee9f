// LQR / Kalman gains: closed forms, residuals on a badly scaled modal model.
#include "numerics/design/lqr.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "rt/core/error.hpp"
#include "numerics/design/discretize.hpp"
#include "test_systems.hpp"

namespace amb::design {
namespace {

TEST(Lqr, DoubleIntegratorClosedForm) {
  // x'' = u, Q = I, R = 1: X = [sqrt3 1; 1 sqrt3], K = [1, sqrt(3)] (textbook).
  Mat A(2, 2), B(2, 1);
  A << 0, 1, 0, 0;
  B << 0, 1;
  const auto r = lqr(A, B, Mat::Identity(2, 2), Mat::Identity(1, 1));
  // O(1) well-conditioned numbers: 1e-12 absolute is ~1e4 ulps of slack.
  EXPECT_NEAR(r.K(0, 0), 1.0, 1e-12);
  EXPECT_NEAR(r.K(0, 1), std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(r.X(0, 0), std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(r.X(0, 1), 1.0, 1e-12);
  EXPECT_LE(r.residual_rel, 1e-13);
  // closed loop s^2 + sqrt3 s + 1: poles -sqrt3/2 +- j/2
  for (Eigen::Index i = 0; i < 2; ++i) {
    EXPECT_NEAR(r.closed_loop_poles(i).real(), -std::sqrt(3.0) / 2, 1e-12);
    EXPECT_NEAR(std::abs(r.closed_loop_poles(i).imag()), 0.5, 1e-12);
  }
}

TEST(Dlqr, ScalarClosedForm) {
  // x = a^2 x - (abx)^2/(r + b^2 x) + q ; K = a b x / (r + b^2 x).
  const double a = 1.1, b = 0.2, q = 1.0, r = 0.1;
  const double p = r - a * a * r - q * b * b;
  const double x = (-p + std::sqrt(p * p + 4 * b * b * q * r)) / (2 * b * b);
  const double k = a * b * x / (r + b * b * x);
  const auto res = dlqr(Mat::Constant(1, 1, a), Mat::Constant(1, 1, b), Mat::Constant(1, 1, q),
                        Mat::Constant(1, 1, r));
  EXPECT_NEAR(res.X(0, 0), x, 1e-12 * x);
  EXPECT_NEAR(res.K(0, 0), k, 1e-12 * k);
  EXPECT_NEAR(res.closed_loop_poles(0).real(), a - b * k, 1e-12);
}

TEST(Kalman, ScalarClosedForm) {
  // 2 a p - c^2 p^2 / re + g^2 qe = 0 -> p = re (a + sqrt(a^2 + c^2 g^2 qe / re)) / c^2, L = p c / re.
  const double a = -0.5, g = 0.7, c = 2.0, qe = 150, re = 0.05;
  const double p = re * (a + std::sqrt(a * a + c * c * g * g * qe / re)) / (c * c);
  const auto kf = kalman(Mat::Constant(1, 1, a), Mat::Constant(1, 1, g), Mat::Constant(1, 1, c),
                         Mat::Constant(1, 1, qe), Mat::Constant(1, 1, re));
  EXPECT_NEAR(kf.P(0, 0), p, 1e-12 * p);
  EXPECT_NEAR(kf.L(0, 0), p * c / re, 1e-12 * p * c / re);
  EXPECT_NEAR(kf.estimator_poles(0).real(), a - p * c * c / re, 1e-10);
}

TEST(Dkalman, ScalarPredictorAndFilterGains) {
  // P = a^2 P - a^2 P^2 c^2/(c^2 P + re) + g^2 qe (scalar DARE of the dual problem).
  const double a = 0.9, g = 1.0, c = 1.0, qe = 0.2, re = 0.5;
  const double w = g * g * qe;
  // c^2 P^2 + (re - a^2 re - w c^2) P - w re = 0
  const double bq = re - a * a * re - w * c * c;
  const double P = (-bq + std::sqrt(bq * bq + 4 * c * c * w * re)) / (2 * c * c);
  const auto kf = dkalman(Mat::Constant(1, 1, a), Mat::Constant(1, 1, g), Mat::Constant(1, 1, c),
                          Mat::Constant(1, 1, qe), Mat::Constant(1, 1, re));
  EXPECT_NEAR(kf.P(0, 0), P, 1e-12);
  EXPECT_NEAR(kf.M(0, 0), P * c / (c * c * P + re), 1e-12);
  EXPECT_NEAR(kf.L(0, 0), a * P * c / (c * c * P + re), 1e-12);
}

TEST(Lqr, ResidualsOnTwentyStateModalSystem) {
  // 10 modes 8 Hz..1.2 kHz, zeta to 0.003, companion form (w^2 up to 5.7e7
  // next to 1), B/C random over 3/2 decades: 1e-10 relative is the requirement.
  const auto sys = testing::modal_companion(10, 2, 2, 2024);
  const Mat Q = 1e6 * sys.C.transpose() * sys.C + Mat::Identity(20, 20);
  const auto r = lqr(sys.A, sys.B, Q, 0.1 * Mat::Identity(2, 2));
  EXPECT_LE(r.residual_rel, 1e-10);
  for (Eigen::Index i = 0; i < r.closed_loop_poles.size(); ++i) {
    EXPECT_LT(r.closed_loop_poles(i).real(), 0.0);
  }
  const auto kf = kalman(sys.A, 0.7 * Mat::Identity(20, 20), sys.C, 150 * Mat::Identity(20, 20),
                         0.05 * Mat::Identity(2, 2));
  EXPECT_LE(kf.residual_rel, 1e-10);
  for (Eigen::Index i = 0; i < kf.estimator_poles.size(); ++i) {
    EXPECT_LT(kf.estimator_poles(i).real(), 0.0);
  }
  const auto d = c2d_zoh(sys, 1e-4);
  const auto rd = dlqr(d.A, d.B, Q, 0.1 * Mat::Identity(2, 2));
  EXPECT_LE(rd.residual_rel, 1e-10);
  const auto kd = dkalman(d.A, d.B, d.C, Mat::Identity(2, 2), 0.05 * Mat::Identity(2, 2));
  EXPECT_LE(kd.residual_rel, 1e-10);
}

TEST(Lqr, MalformedInputs) {
  const Mat A = Mat::Identity(2, 2), B = Mat::Ones(2, 1);
  try {
    lqr(A, B, Mat::Identity(2, 2), Mat::Zero(1, 1));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/R");
  }
  try {
    kalman(A, Mat::Identity(2, 2), Mat::Ones(1, 2), Mat::Identity(3, 3), Mat::Identity(1, 1));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/Qe");
  }
  try {
    kalman(A, Mat::Identity(2, 2), Mat::Ones(1, 2), Mat::Identity(2, 2), Mat::Constant(1, 1, -1));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/Re");
  }
}

}  // namespace
}  // namespace amb::design
