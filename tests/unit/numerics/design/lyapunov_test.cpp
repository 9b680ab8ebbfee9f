// Lyapunov equations and Gramians.
#include "numerics/design/lyapunov.hpp"

#include <gtest/gtest.h>

#include "rt/core/error.hpp"
#include "numerics/design/discretize.hpp"
#include "test_systems.hpp"

namespace amb::design {
namespace {

TEST(Lyap, ScalarClosedForm) {
  // 2 a x + q = 0 -> x = -q / (2a)
  const auto r = lyap(Mat::Constant(1, 1, -2.0), Mat::Constant(1, 1, 3.0));
  EXPECT_NEAR(r.X(0, 0), 0.75, 1e-15);
  // a^2 x - x + q = 0 -> x = q / (1 - a^2)
  const auto d = dlyap(Mat::Constant(1, 1, 0.5), Mat::Constant(1, 1, 3.0));
  EXPECT_NEAR(d.X(0, 0), 4.0, 1e-14);
}

TEST(Gramians, FirstOrderLagClosedForm) {
  // 1/(s+a), b = c = 1: Wc = Wo = 1/(2a); hsv = 1/(2a).
  StateSpace s{Mat::Constant(1, 1, -4.0), Mat::Constant(1, 1, 1.0), Mat::Constant(1, 1, 1.0),
               Mat::Zero(1, 1), {}, {}};
  const auto g = gramians(s);
  EXPECT_NEAR(g.Wc(0, 0), 0.125, 1e-15);
  EXPECT_NEAR(g.Wo(0, 0), 0.125, 1e-15);
  EXPECT_NEAR((g.Lc * g.Lc.transpose())(0, 0), 0.125, 1e-15);
}

TEST(Gramians, ResidualsOnBadlyScaledModalSystem) {
  // Same badly scaled 20-state plant as the Riccati tests; requirement 1e-10.
  const auto sys = testing::modal_companion(10, 2, 2, 99);
  const auto g = gramians(sys);
  EXPECT_LE(g.residual_c, 1e-10);
  EXPECT_LE(g.residual_o, 1e-10);
  const auto l = lyap(sys.A, sys.B * sys.B.transpose());
  EXPECT_LE(l.residual_rel, 1e-10);
  // the two routes (Bartels-Stewart vs Hammarling) agree on the big entries
  EXPECT_LE((l.X - g.Wc).norm(), 1e-8 * g.Wc.norm());
  const auto d = c2d_zoh(sys, 1e-4);
  const auto gd = gramians(d);
  EXPECT_LE(gd.residual_c, 1e-10);
  EXPECT_LE(gd.residual_o, 1e-10);
  const auto ld = dlyap(d.A, d.B * d.B.transpose());
  EXPECT_LE(ld.residual_rel, 1e-10);
}

TEST(Gramians, UnstableSystemThrows) {
  StateSpace s{Mat::Constant(1, 1, 1.0), Mat::Constant(1, 1, 1.0), Mat::Constant(1, 1, 1.0),
               Mat::Zero(1, 1), {}, {}};
  EXPECT_THROW(gramians(s), NumericError);
  EXPECT_THROW(lyap(Mat::Identity(2, 2), Mat::Identity(3, 3)), ConfigError);
}

}  // namespace
}  // namespace amb::design
