#include "rt/control/state_space_controller.hpp"

#include <gtest/gtest.h>

#include <random>

namespace amb::control {
namespace {

// A seeded random, strictly stable discrete system: A scaled to spectral
// radius 0.9 (so the reference recursion stays bounded and errors do not grow).
DiscreteStateSpace random_system(int n, int ny, int nu, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> dist(-1.0, 1.0);
  auto fill = [&](Mat& m, int r, int c) {
    m.resize(r, c);
    for (int i = 0; i < r; ++i)
      for (int j = 0; j < c; ++j) m(i, j) = dist(rng);
  };
  DiscreteStateSpace sys;
  fill(sys.A, n, n);
  const double rho = sys.A.eigenvalues().cwiseAbs().maxCoeff();
  sys.A *= 0.9 / rho;
  fill(sys.B, n, ny);
  fill(sys.C, nu, n);
  fill(sys.D, nu, ny);
  sys.ts_s = 1e-4;
  return sys;
}

// Reference: the textbook recursion with plain dynamic Eigen matrices,
// u = C x + D y first, then x = A x + B y. The packed single-product
// implementation sums the same terms in a different order, so agreement is to
// rounding: |u| = O(10) here, and a relative 1e-12 leaves ~4 digits of margin
// over n * eps accumulated through a contraction (rho = 0.9).
void compare_with_direct(int n, int ny, int nu, unsigned seed) {
  const DiscreteStateSpace sys = random_system(n, ny, nu, seed);
  const StateSpaceParams p = make_state_space_params(sys, 1e-4);
  StateSpaceState s = make_state_space_state(p);
  Vec x = Vec::Zero(n);
  std::mt19937 rng(seed + 1);
  std::normal_distribution<double> noise(0.0, 1.0);
  Vec y(ny), u_ref(nu), u(nu);
  double max_err = 0.0, max_u = 0.0;
  for (int k = 0; k < 2000; ++k) {
    for (int i = 0; i < ny; ++i) y[i] = noise(rng);
    u_ref = sys.C * x + sys.D * y;
    x = sys.A * x + sys.B * y;
    ASSERT_EQ(state_space_step(p, s, y, u), StepStatus::kOk);
    max_err = std::max(max_err, (u - u_ref).cwiseAbs().maxCoeff());
    max_u = std::max(max_u, u_ref.cwiseAbs().maxCoeff());
  }
  EXPECT_LE(max_err, 1e-12 * max_u) << "n=" << n;
  EXPECT_LE((s.x() - x).cwiseAbs().maxCoeff(), 1e-12 * (1.0 + x.cwiseAbs().maxCoeff()));
  EXPECT_GT(max_u, 1.0);  // the comparison is not between two zeros
}

TEST(StateSpaceController, MatchesDirectEigenRecursion6States) { compare_with_direct(6, 4, 4, 11); }
TEST(StateSpaceController, MatchesDirectEigenRecursionAtMaximumSize) {
  compare_with_direct(kMaxStates, kMaxIo, kMaxIo, 12);
}
TEST(StateSpaceController, MatchesDirectEigenRecursionNonSquare) { compare_with_direct(5, 3, 7, 13); }

TEST(StateSpaceController, DimensionMismatchAndNonFinite) {
  const StateSpaceParams p = make_state_space_params(random_system(6, 4, 4, 3));
  StateSpaceState s = make_state_space_state(p);
  Vec y3 = Vec::Zero(3), u4(4), y4 = Vec::Ones(4);
  EXPECT_EQ(state_space_step(p, s, y3, u4), StepStatus::kDimensionMismatch);
  y4[1] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(state_space_step(p, s, y4, u4), StepStatus::kNonFinite);
  EXPECT_EQ(u4, Vec::Zero(4));
  EXPECT_EQ(s.x(), Vec::Zero(6));
}

TEST(StateSpaceController, RejectsOversizeAndInconsistentSystems) {
  EXPECT_THROW(make_state_space_params(random_system(kMaxStates + 1, 4, 4, 1)), ConfigError);
  EXPECT_THROW(make_state_space_params(random_system(4, kMaxIo + 1, 4, 1)), ConfigError);
  DiscreteStateSpace bad = random_system(4, 2, 2, 1);
  bad.D.resize(2, 3);
  EXPECT_THROW(make_state_space_params(bad), ConfigError);
  DiscreteStateSpace wrong_ts = random_system(4, 2, 2, 1);
  EXPECT_THROW(make_state_space_params(wrong_ts, 2e-4), ConfigError);
  DiscreteStateSpace nan = random_system(4, 2, 2, 1);
  nan.A(1, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(make_state_space_params(nan), ConfigError);
}

}  // namespace
}  // namespace amb::control
