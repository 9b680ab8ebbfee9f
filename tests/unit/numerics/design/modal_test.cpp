// Modal form: eigenvalues, transfer function, ordering, normalisation,
// near-repeated and exactly repeated modes.
#include "numerics/design/modal.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "rt/core/error.hpp"
#include "numerics/design/interconnect.hpp"
#include "test_systems.hpp"

namespace amb::design {
namespace {

double rel(const CMat& a, const CMat& b) { return (a - b).norm() / std::max(b.norm(), 1e-300); }

/// Reference G(s) of the stored matrices in extended precision (x87 long
/// double, eps ~ 1e-19): the test systems have w^2 ~ 6e7 entries, so a
/// double-precision reference would itself carry ~1e-9 relative error.
CMat reference_tf(const StateSpace& a, cdouble s) {
  using CL = std::complex<long double>;
  using CML = Eigen::Matrix<CL, Eigen::Dynamic, Eigen::Dynamic>;
  CML M = -a.A.cast<long double>().cast<CL>();
  M.diagonal().array() += CL(s.real(), s.imag());
  const CML X = M.partialPivLu().solve(a.B.cast<long double>().cast<CL>());
  const CML G = a.C.cast<long double>().cast<CL>() * X + a.D.cast<long double>().cast<CL>();
  CMat out(G.rows(), G.cols());
  for (Eigen::Index i = 0; i < G.rows(); ++i)
    for (Eigen::Index j = 0; j < G.cols(); ++j)
      out(i, j) = cdouble(static_cast<double>(G(i, j).real()), static_cast<double>(G(i, j).imag()));
  return out;
}

void expect_tf_preserved(const StateSpace& a, const StateSpace& b, double tol) {
  for (double f : {0.0, 3.0, 75.0, 250.0, 376.0, 1000.0, 5000.0}) {
    const cdouble s(0, 2 * kPi * f);
    EXPECT_LE(rel(reference_tf(b, s), reference_tf(a, s)), tol) << "f = " << f;
  }
}

void expect_block_structure(const ModalResult& m) {
  const auto& A = m.sys.A;
  Mat mask = Mat::Zero(A.rows(), A.cols());
  for (Eigen::Index b = 0; b < m.n_blocks(); ++b) {
    const auto s0 = m.block_start[static_cast<std::size_t>(b)];
    const auto sz = m.block_size[static_cast<std::size_t>(b)];
    mask.block(s0, s0, sz, sz).setOnes();
    if (sz == 2) {
      EXPECT_EQ(A(s0, s0), A(s0 + 1, s0 + 1));      // [sigma w; -w sigma]
      EXPECT_EQ(A(s0, s0 + 1), -A(s0 + 1, s0));
      EXPECT_GT(A(s0, s0 + 1), 0.0);
    }
    if (b > 0) {
      // ordered by |lambda|; members of a repeated-eigenvalue cluster are
      // equal to rounding (1e-12 relative) and may come in either order
      EXPECT_LE(m.omega_n_rad_s(b - 1), m.omega_n_rad_s(b) * (1 + 1e-12));
    }
  }
  EXPECT_EQ((A.array() * (1 - mask.array())).matrix().norm(), 0.0);
}

TEST(Modal, BadlyScaledModalSystem) {
  const auto sys0 = testing::modal_companion(10, 2, 2, 11);
  // physical FEM-like coordinates [q; q'], q = Phi eta, hide the structure
  const auto sys = testing::fem_like(sys0, 12);
  const auto m = modal_form(sys);
  ASSERT_EQ(m.n_blocks(), 10);
  expect_block_structure(m);
  // eigenvalues preserved: compare with the known companion-form poles
  Eigen::EigenSolver<Mat> es(sys0.A);
  for (Eigen::Index b = 0; b < m.n_blocks(); ++b) {
    double best = 1e300;
    for (Eigen::Index i = 0; i < es.eigenvalues().size(); ++i) {
      best = std::min(best, std::abs(es.eigenvalues()(i) - m.poles(b)));
    }
    // eigenvalues 50 .. 7.5e3 rad/s of a w^2 ~ 6e7 matrix, known exactly
    // from the companion blocks: 1e-9 relative
    EXPECT_LE(best, 1e-9 * std::abs(m.poles(b)));
  }
  // natural frequencies 8 Hz .. 1.2 kHz in increasing order
  EXPECT_NEAR(m.omega_n_rad_s(0), 2 * kPi * 8, 1e-6);
  EXPECT_NEAR(m.omega_n_rad_s(9), 2 * kPi * 1200, 1e-4);
  expect_tf_preserved(sys, m.sys, 1e-9);
  // T and Tinv are inverse, x = T xi
  EXPECT_LE((m.T * m.Tinv - Mat::Identity(20, 20)).norm(), 1e-9);
  // normalisation: ||B_i|| = ||C_i|| per block, C_i e2 minimal
  for (Eigen::Index b = 0; b < m.n_blocks(); ++b) {
    const auto s0 = m.block_start[static_cast<std::size_t>(b)];
    const double nb = m.sys.B.middleRows(s0, 2).norm(), nc = m.sys.C.middleCols(s0, 2).norm();
    EXPECT_NEAR(nb, nc, 1e-10 * nc);
    EXPECT_GE(m.sys.C.col(s0).norm(), m.sys.C.col(s0 + 1).norm());
  }
}

TEST(Modal, NearRepeatedModesOfTwoPlanes) {
  // Two bearing planes: the 2nd and 3rd modes 5% apart, plus an exactly
  // symmetric copy (identical planes -> exactly repeated eigenvalues).
  StateSpace s = testing::modal_companion(4, 2, 2, 21, 50, 400, 0.02, 0.01);
  // put mode 2 at 1.05 x mode 1 frequency
  const double w1 = std::sqrt(-s.A(3, 2)), w2 = 1.05 * w1;
  s.A(5, 4) = -w2 * w2;
  const auto sim = testing::fem_like(s, 22);
  const auto m = modal_form(sim);
  expect_block_structure(m);
  expect_tf_preserved(sim, m.sys, 1e-9);

  // exactly repeated: two identical, decoupled planes
  StateSpace one = testing::modal_companion(3, 1, 1, 23, 50, 400, 0.02, 0.01);
  StateSpace two = append(one, one);
  two.B(1, 1) = 0.3;  // couple the second input a little into plane 1 (still diagonalisable)
  // interleave-compatible: append keeps (eta, eta') pairs adjacent
  const auto sim2 = testing::fem_like(two, 24);
  const auto m2 = modal_form(sim2);
  ASSERT_EQ(m2.n_blocks(), 6);
  expect_block_structure(m2);
  for (Eigen::Index b = 0; b < 6; b += 2) {
    EXPECT_NEAR(m2.omega_n_rad_s(b), m2.omega_n_rad_s(b + 1), 1e-7 * m2.omega_n_rad_s(b));
  }
  expect_tf_preserved(sim2, m2.sys, 1e-8);
}

TEST(Modal, RealPolesAreOneByOneBlocks) {
  StateSpace s{Mat(3, 3), Mat::Ones(3, 1), Mat::Ones(1, 3), Mat::Zero(1, 1), {}, {}};
  s.A << -3, 0, 0, 0, -1, 2, 0, -2, -1;
  const auto m = modal_form(testing::similarity(s, 5));
  ASSERT_EQ(m.n_blocks(), 2);
  EXPECT_EQ(m.block_size[0], 2);  // |-1 +- 2j| = 2.236 < 3
  EXPECT_EQ(m.block_size[1], 1);
  EXPECT_NEAR(m.poles(1).real(), -3.0, 1e-12);
  EXPECT_NEAR(m.zeta(0), 1.0 / std::sqrt(5.0), 1e-12);
}

TEST(Modal, DefectiveMatrixThrows) {
  StateSpace s{Mat(2, 2), Mat::Ones(2, 1), Mat::Ones(1, 2), Mat::Zero(1, 1), {}, {}};
  s.A << -1, 1, 0, -1;  // Jordan block
  EXPECT_THROW(modal_form(s), NumericError);
}

}  // namespace
}  // namespace amb::design
