// Balancing and balanced reduction.
#include "numerics/design/balance.hpp"

#include <gtest/gtest.h>

#include "rt/core/error.hpp"
#include "numerics/design/lyapunov.hpp"
#include "test_systems.hpp"

namespace amb::design {
namespace {

TEST(Balance, HsvInvariantUnderSimilarity) {
  const auto sys = testing::random_stable(12, 2, 2, 31);
  const auto sim = testing::similarity(sys, 32);
  const Vec h1 = hankel_singular_values(sys), h2 = hankel_singular_values(sim);
  ASSERT_EQ(h1.size(), 12);
  for (Eigen::Index i = 0; i < 12; ++i) {
    // square-root method keeps small hsv to relative accuracy ~ eps * cond(T):
    // 1e-8 relative per value is the requirement
    EXPECT_NEAR(h1(i), h2(i), 1e-8 * h1(i)) << i;
  }
}

TEST(Balance, BalancedGramiansAreDiagonalHsv) {
  const auto sys = testing::random_stable(10, 2, 3, 41);
  const auto b = balanced_realization(sys);
  const auto g = gramians(b.sys);
  const Mat S = b.hsv.asDiagonal();
  EXPECT_LE((g.Wc - S).norm(), 1e-9 * b.hsv(0));
  EXPECT_LE((g.Wo - S).norm(), 1e-9 * b.hsv(0));
  EXPECT_LE(b.balance_error, 1e-9);
  EXPECT_LE((b.T * b.Tinv - Mat::Identity(10, 10)).norm(), 1e-9);
}

TEST(Balance, FirstOrderHinfNorm) {
  // ||a/(s+a) * 3||_inf = 3 at w = 0
  StateSpace s{Mat::Constant(1, 1, -2.0), Mat::Constant(1, 1, 2.0), Mat::Constant(1, 1, 3.0),
               Mat::Zero(1, 1), {}, {}};
  const auto h = hinf_norm(s);
  EXPECT_NEAR(h.first, 3.0, 1e-9);
}

TEST(Reduce, SpaKeepsDcGainAndMeetsBound) {
  const auto sys = testing::random_stable(14, 2, 2, 51);
  const auto r = reduce(sys, 5, ReductionMethod::kSingularPerturbation);
  ASSERT_EQ(r.sys.A.rows(), 5);
  const Mat G0 = sys.D - sys.C * sys.A.partialPivLu().solve(sys.B);
  const Mat Gr0 = r.sys.D - r.sys.C * r.sys.A.partialPivLu().solve(r.sys.B);
  // SPA matches G(0) exactly in exact arithmetic: 1e-9 relative
  EXPECT_LE((G0 - Gr0).norm(), 1e-9 * G0.norm());
  EXPECT_NEAR(r.error_bound, 2 * r.hsv.tail(9).sum(), 1e-15 * r.error_bound);
  // hsv(r+1) <= ||G - Gr||_inf <= 2 sum discarded (AB13DD measures it to 1e-10)
  EXPECT_LE(r.hinf_error, r.error_bound * (1 + 1e-8));
  EXPECT_GE(r.hinf_error, r.hsv(5) * (1 - 1e-8));
}

TEST(Reduce, TruncationMeetsBound) {
  const auto sys = testing::random_stable(14, 2, 2, 61);
  const auto r = reduce(sys, 6, ReductionMethod::kTruncation);
  ASSERT_EQ(r.sys.A.rows(), 6);
  EXPECT_LE(r.hinf_error, r.error_bound * (1 + 1e-8));
  EXPECT_GE(r.hinf_error, r.hsv(6) * (1 - 1e-8));
  EXPECT_LE((r.sys.D - sys.D).norm(), 1e-15);  // truncation keeps D
  EXPECT_THROW(reduce(sys, 15), ConfigError);
}

TEST(Reduce, UnstableSystemThrows) {
  StateSpace s{Mat::Identity(2, 2), Mat::Ones(2, 1), Mat::Ones(1, 2), Mat::Zero(1, 1), {}, {}};
  EXPECT_THROW(reduce(s, 1), NumericError);
  EXPECT_THROW(balanced_realization(s), NumericError);
}

}  // namespace
}  // namespace amb::design
