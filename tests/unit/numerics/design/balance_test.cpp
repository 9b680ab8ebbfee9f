// Balancing and balanced reduction.
#include "numerics/design/balance.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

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

// A system with a known additive split G = G_s + G_u: a random stable part
// (12 states, seeded) plus an unstable part with poles 0.5 +- 3i and 2 (3
// states), hidden by a random similarity. The stable part, its Hankel singular
// values and the unstable poles are known from the construction, not from the
// code under test.
struct SplitSystem {
  StateSpace stable, full;
  std::vector<cdouble> unstable_poles{{0.5, 3.0}, {0.5, -3.0}, {2.0, 0.0}};
};

SplitSystem split_system(unsigned seed) {
  SplitSystem s;
  s.stable = testing::random_stable(12, 2, 2, seed);
  Mat Au(3, 3);
  Au << 0.5, 3.0, 0.0, -3.0, 0.5, 0.0, 0.0, 0.0, 2.0;
  std::mt19937 gen(seed + 7);
  std::normal_distribution<double> nd(0.0, 1.0);
  Mat Bu(3, 2), Cu(2, 3);
  for (Eigen::Index i = 0; i < Bu.size(); ++i) Bu(i) = nd(gen);
  for (Eigen::Index i = 0; i < Cu.size(); ++i) Cu(i) = nd(gen);
  StateSpace blk;
  blk.A = Mat::Zero(15, 15);
  blk.A.topLeftCorner(12, 12) = s.stable.A;
  blk.A.bottomRightCorner(3, 3) = Au;
  blk.B = Mat(15, 2);
  blk.B << s.stable.B, Bu;
  blk.C = Mat(2, 15);
  blk.C << s.stable.C, Cu;
  blk.D = Mat::Constant(2, 2, 0.1);
  s.stable.D = blk.D;
  s.full = testing::similarity(blk, seed + 11);
  return s;
}

CMat freq_response(const StateSpace& s, double w) {
  const auto n = s.A.rows();
  const CMat jwA = cdouble(0, w) * CMat::Identity(n, n) - s.A.cast<cdouble>();
  return s.C.cast<cdouble>() * jwA.partialPivLu().solve(s.B.cast<cdouble>()) + s.D.cast<cdouble>();
}

TEST(ReduceStablePart, KeepsUnstablePolesDcGainAndTheStablePartsBound) {
  const SplitSystem s = split_system(71);
  const auto r = reduce_stable_part(s.full, 8, ReductionMethod::kSingularPerturbation);
  ASSERT_EQ(r.sys.A.rows(), 8);
  ASSERT_EQ(r.unstable_order, 3);
  // The unstable poles, kept exactly: eigenvalues of the leading 3 x 3 block.
  // 1e-9 relative: the poles are well separated (eigenvalue condition ~ the
  // similarity's, ~10), so eps * ||A|| * kappa ~ 1e-13.
  const CVec lu = Eigen::EigenSolver<Mat>(r.sys.A.topLeftCorner(3, 3)).eigenvalues();
  for (const cdouble p : s.unstable_poles) {
    double best = 1e300;
    for (Eigen::Index i = 0; i < lu.size(); ++i) best = std::min(best, std::abs(lu(i) - p));
    EXPECT_LT(best, 1e-9 * std::abs(p)) << p;
  }
  // The rest of the reduced model is stable.
  const CVec ls = Eigen::EigenSolver<Mat>(r.sys.A.bottomRightCorner(5, 5)).eigenvalues();
  for (Eigen::Index i = 0; i < ls.size(); ++i) EXPECT_LT(ls(i).real(), 0.0);
  // DC gain: SPA keeps G_s(0) exactly in exact arithmetic and G_u is kept, so
  // G(0) = Gr(0). 1e-9 relative: the computation passes through similarities
  // of condition ~1e2 (the hidden one, the Schur separation, the balancing),
  // eps * 1e2 * cond(A) ~ 1e-12.
  const Mat G0 = s.full.D - s.full.C * s.full.A.partialPivLu().solve(s.full.B);
  const Mat Gr0 = r.sys.D - r.sys.C * r.sys.A.partialPivLu().solve(r.sys.B);
  EXPECT_LE((G0 - Gr0).norm(), 1e-9 * G0.norm());
  // Hankel singular values of the stable part = those of the known G_s (our
  // square-root Gramian route, not SLICOT's), 1e-8 relative as above.
  const Vec hs = hankel_singular_values(s.stable);
  ASSERT_EQ(r.hsv.size(), 12);
  for (Eigen::Index i = 0; i < 12; ++i) EXPECT_NEAR(r.hsv(i), hs(i), 1e-8 * hs(0)) << i;
  // Error bound of the stable part, 5 of 12 states kept:
  // hsv(6) <= ||G - Gr||_inf <= 2 sum_{i > 5} hsv(i), checked on a dense grid
  // of the true frequency responses (G_u cancels exactly in the difference).
  const double bound = 2.0 * hs.tail(7).sum();
  EXPECT_NEAR(r.error_bound, bound, 1e-8 * bound);
  double grid_max = 0;
  for (int k = 0; k <= 4000; ++k) {
    const double w = std::pow(10.0, -3.0 + 6.0 * k / 4000.0);
    const CMat e = freq_response(s.full, w) - freq_response(r.sys, w);
    grid_max = std::max(grid_max, Eigen::JacobiSVD<CMat>(e).singularValues()(0));
  }
  EXPECT_LE(grid_max, bound * (1 + 1e-8));
  EXPECT_LE(grid_max, r.hinf_error * (1 + 1e-6));  // AB13DD's is the supremum
  EXPECT_GE(r.hinf_error, hs(5) * (1 - 1e-8));
  EXPECT_LE(r.hinf_error, bound * (1 + 1e-8));
}

TEST(ReduceStablePart, AStableSystemReducesAsReduceDoes) {
  const auto sys = testing::random_stable(14, 2, 2, 51);
  const auto a = reduce(sys, 5), b = reduce_stable_part(sys, 5);
  EXPECT_EQ(b.unstable_order, 0);
  ASSERT_EQ(b.sys.A.rows(), 5);
  for (double w : {0.0, 0.3, 1.0, 3.0, 10.0})
    EXPECT_LE((freq_response(a.sys, w) - freq_response(b.sys, w)).norm(), 1e-8 * freq_response(sys, w).norm()) << w;
  EXPECT_NEAR(a.hinf_error, b.hinf_error, 1e-6 * a.hinf_error);
}

TEST(ReduceStablePart, AnOrderBelowTheUnstablePolesIsRefused) {
  const SplitSystem s = split_system(81);
  try {
    (void)reduce_stable_part(s.full, 2);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/order");
  }
}

}  // namespace
}  // namespace amb::design
