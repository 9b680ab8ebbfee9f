// Riccati equations: closed forms and residuals on a badly scaled modal model.
#include "numerics/design/riccati.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "rt/core/error.hpp"
#include "numerics/design/discretize.hpp"
#include "test_systems.hpp"

namespace amb::design {
namespace {

TEST(Care, ScalarClosedForm) {
  // 2 a x - b^2 x^2 / r + q = 0  ->  x = r (a + sqrt(a^2 + b^2 q / r)) / b^2.
  const double a = 1.0, b = 2.0, q = 3.0, r = 0.5;
  const double x = r * (a + std::sqrt(a * a + b * b * q / r)) / (b * b);
  const auto res = care(Mat::Constant(1, 1, a), Mat::Constant(1, 1, b), Mat::Constant(1, 1, q),
                        Mat::Constant(1, 1, r));
  // Scalar well-conditioned problem: agreement to a few ulps of x (~1); 1e-12
  // leaves room for the QZ-based solver's rounding.
  EXPECT_NEAR(res.X(0, 0), x, 1e-12 * x);
  EXPECT_LE(res.residual_rel, 1e-13);
  // closed loop a - b^2 x / r = -sqrt(a^2 + b^2 q / r)
  EXPECT_NEAR(res.closed_loop_poles(0).real(), -std::sqrt(a * a + b * b * q / r), 1e-10);
}

// The route by problem (issue 14): the Schur method (SB02MD) where R is well
// conditioned, SB02OD's pencil where it is not, both against the closed form
// of 40 decoupled scalar channels (diagonal A, some unstable, B = I): x_i =
// r_i (a_i + sqrt(a_i^2 + q_i / r_i)). 1e-11 relative: each channel is a
// well-conditioned scalar problem; the 40 x 40 Schur form or pencil mixes
// the channels only through rounding (TB01ID balancing, reordering), and the
// Newton step tightens the residual.
TEST(Care, SchurRouteWhereRIsWellConditionedAndBothMatchTheClosedForm) {
  const int n = 40;
  Vec a(n), q(n);
  for (int i = 0; i < n; ++i) {
    a(i) = (i % 3 == 0 ? 1.0 : -1.0) * (0.5 + 0.37 * i);  // every third unstable
    q(i) = 1.0 + 0.1 * i;
  }
  for (double r_small : {0.5, 1e-9}) {
    Vec r = Vec::Ones(n);
    r(n - 1) = r_small;  // cond(R) 2 or 1e9
    const auto res = care(a.asDiagonal(), Mat::Identity(n, n), q.asDiagonal(), r.asDiagonal());
    EXPECT_EQ(res.route, r_small > 1e-6 ? "SB02MD" : "SB02OD");
    for (int i = 0; i < n; ++i) {
      const double x = r(i) * (a(i) + std::sqrt(a(i) * a(i) + q(i) / r(i)));
      EXPECT_NEAR(res.X(i, i), x, 1e-11 * x) << res.route << " channel " << i;
    }
    EXPECT_LT((res.X - Mat(res.X.diagonal().asDiagonal())).norm(), 1e-10 * res.X.norm());  // decoupled
    EXPECT_LE(res.residual_rel, 1e-13);
  }
  // A cross term keeps SB02OD (SB02MD has no N).
  const auto with_n = care(a.asDiagonal(), Mat::Identity(n, n), q.asDiagonal(), Mat::Identity(n, n),
                           Mat::Constant(n, n, 0.01));
  EXPECT_EQ(with_n.route, "SB02OD");
}

TEST(Care, CrossTermEqualsShiftedProblem) {
  // With N, completing the square gives the N-free CARE for
  // A - B R^-1 N', Q - N R^-1 N' (exact identity, no approximation).
  Mat A(2, 2), B(2, 1), Q = Mat::Identity(2, 2) * 2, R = Mat::Identity(1, 1), N(2, 1);
  A << 0, 1, 2, -1;
  B << 0, 1;
  N << 0.3, 0.1;
  const auto r1 = care(A, B, Q, R, N);
  const auto r2 = care(A - B * N.transpose(), B, Q - N * N.transpose(), R);
  // both conditioned ~1: 1e-10 absolute on entries of size ~1-10
  EXPECT_LE((r1.X - r2.X).norm(), 1e-10 * r2.X.norm());
  EXPECT_LE(r1.residual_rel, 1e-12);
}

TEST(Dare, ScalarClosedForm) {
  // x = a^2 x - (a b x)^2 / (r + b^2 x) + q  <=>  b^2 x^2 + (r - a^2 r - q b^2) x - q r = 0.
  const double a = 1.2, b = 0.5, q = 2.0, r = 0.3;
  const double p = r - a * a * r - q * b * b;
  const double x = (-p + std::sqrt(p * p + 4 * b * b * q * r)) / (2 * b * b);
  const auto res = dare(Mat::Constant(1, 1, a), Mat::Constant(1, 1, b), Mat::Constant(1, 1, q),
                        Mat::Constant(1, 1, r));
  EXPECT_NEAR(res.X(0, 0), x, 1e-12 * x);
  EXPECT_LE(res.residual_rel, 1e-13);
}

TEST(Care, ResidualOnBadlyScaledModalSystem) {
  // 10 modes 8 Hz .. 1.2 kHz, zeta down to 0.003, w^2 ~ 6e7 next to 1:
  // the requirement is 1e-10 relative residual in the original coordinates.
  const auto sys = testing::modal_companion(10, 2, 2, 42);
  const Mat Q = sys.C.transpose() * sys.C * 1e4 + 1e-6 * Mat::Identity(20, 20);
  const Mat R = Mat::Identity(2, 2);
  const auto res = care(sys.A, sys.B, Q, R);
  EXPECT_LE(res.residual_rel, 1e-10);
  EXPECT_LE(care_residual(sys.A, sys.B, Q, R, Mat(), res.X), 1e-10);
  for (Eigen::Index i = 0; i < res.closed_loop_poles.size(); ++i) {
    EXPECT_LT(res.closed_loop_poles(i).real(), 0.0);
  }
}

TEST(Dare, ResidualOnBadlyScaledModalSystem) {
  const auto sys = testing::modal_companion(10, 2, 2, 7);
  const auto d = c2d_zoh(sys, 1e-4);
  const Mat Q = d.C.transpose() * d.C * 1e4 + 1e-6 * Mat::Identity(20, 20);
  const Mat R = Mat::Identity(2, 2);
  const auto res = dare(d.A, d.B, Q, R);
  EXPECT_LE(res.residual_rel, 1e-10);
  for (Eigen::Index i = 0; i < res.closed_loop_poles.size(); ++i) {
    EXPECT_LT(std::abs(res.closed_loop_poles(i)), 1.0);
  }
}

TEST(Care, MalformedInputsNameTheField) {
  const Mat A = Mat::Identity(2, 2);
  const Mat B = Mat::Ones(2, 1);
  try {
    care(A, B, Mat::Identity(3, 3), Mat::Identity(1, 1));
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/Q");
  }
  try {
    care(A, B, Mat::Identity(2, 2), Mat::Constant(1, 1, -1.0));
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/R");
  }
  Mat Qn(2, 2);
  Qn << 1, 2, 0, 1;
  EXPECT_THROW(care(A, B, Qn, Mat::Identity(1, 1)), ConfigError);
}

TEST(Care, UnstabilisableThrowsNumericError) {
  // Unstable mode not reachable from B: no stabilising solution exists.
  Mat A(2, 2), B(2, 1);
  A << 1, 0, 0, -1;
  B << 0, 1;
  EXPECT_THROW(care(A, B, Mat::Identity(2, 2), Mat::Identity(1, 1)), NumericError);
}

}  // namespace
}  // namespace amb::design
