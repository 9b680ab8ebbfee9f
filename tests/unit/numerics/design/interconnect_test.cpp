// Interconnections against transfer-function algebra; Hessenberg frequency
// response against direct dense solves.
#include "numerics/design/interconnect.hpp"

#include <gtest/gtest.h>

#include "rt/core/error.hpp"
#include "test_systems.hpp"

namespace amb::design {
namespace {

CMat direct(const StateSpace& s, cdouble p) {
  CMat M = -s.A.cast<cdouble>();
  M.diagonal().array() += p;
  return s.C.cast<cdouble>() * M.partialPivLu().solve(s.B.cast<cdouble>()) + s.D.cast<cdouble>();
}

double rel(const CMat& a, const CMat& b) { return (a - b).norm() / std::max(b.norm(), 1e-300); }

TEST(Interconnect, SeriesParallelFeedbackMatchTransferAlgebra) {
  auto g1 = testing::random_stable(4, 2, 2, 1);
  auto g2 = testing::random_stable(3, 2, 2, 2);
  g1.D << 0.1, 0.0, 0.2, 0.3;
  g2.D << 0.05, -0.1, 0.0, 0.2;
  const auto se = series(g1, g2);
  const auto pa = parallel(g1, g2);
  const auto fb = feedback(g1, g2, -1);
  const auto fp = feedback(g1, g2, +1);
  const auto ap = append(g1, g2);
  for (double w : {0.1, 1.0, 7.0}) {
    const cdouble s(0.0, w);
    const CMat G1 = direct(g1, s), G2 = direct(g2, s);
    const CMat I = CMat::Identity(2, 2);
    // small random systems, cond ~ 1e2: 1e-12 relative
    EXPECT_LE(rel(direct(se, s), G2 * G1), 1e-12);
    EXPECT_LE(rel(direct(pa, s), G1 + G2), 1e-12);
    EXPECT_LE(rel(direct(fb, s), (I + G1 * G2).inverse() * G1), 1e-12);
    EXPECT_LE(rel(direct(fp, s), (I - G1 * G2).inverse() * G1), 1e-12);
    const CMat A = direct(ap, s);
    EXPECT_LE(rel(A.topLeftCorner(2, 2), G1), 1e-12);
    EXPECT_LE(A.topRightCorner(2, 2).norm(), 1e-15);
  }
}

TEST(Interconnect, AlgebraicLoopRejected) {
  // D1 D2 = 1 with positive feedback: I - D2 D1 = 0.
  const auto g = static_gain(Mat::Constant(1, 1, 2.0));
  const auto h = static_gain(Mat::Constant(1, 1, 0.5));
  try {
    feedback(g, h, +1);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/feedback");
  }
  EXPECT_NO_THROW(feedback(g, h, -1));
  EXPECT_THROW(series(g, testing::random_stable(2, 2, 1, 3)), ConfigError);
}

TEST(FrequencyResponse, HessenbergMatchesDenseSolveOnModalSystem) {
  const auto sys = testing::modal_companion(10, 2, 2, 5);
  const Vec w = logspace_grid(2 * kPi * 1, 2 * kPi * 2000, 800);
  const auto fr = frequency_response(sys, w);
  ASSERT_EQ(fr.size(), 800u);
  double worst = 0;
  for (Eigen::Index k = 0; k < w.size(); k += 37) {
    worst = std::max(worst, rel(fr[static_cast<std::size_t>(k)], direct(sys, cdouble(0, w(k)))));
  }
  // both are backward stable; lightly damped resonances (zeta 0.003) amplify
  // rounding by ~1/zeta, so 1e-9 relative
  EXPECT_LE(worst, 1e-9);
}

TEST(FrequencyResponse, DiscreteUsesUnitCircle) {
  // x[k+1] = 0.5 x + u, y = x: G(z) = 1/(z - 0.5)
  DiscreteStateSpace d{Mat::Constant(1, 1, 0.5), Mat::Constant(1, 1, 1.0),
                       Mat::Constant(1, 1, 1.0), Mat::Zero(1, 1), 0.01, {}, {}};
  const Vec w = Vec::Constant(1, 100.0);
  const cdouble z = std::polar(1.0, 100.0 * 0.01);
  EXPECT_LE(std::abs(frequency_response(d, w)[0](0, 0) - 1.0 / (z - 0.5)), 1e-15);
}

}  // namespace
}  // namespace amb::design
