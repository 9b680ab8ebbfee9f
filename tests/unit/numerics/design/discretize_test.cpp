// Discretisation: ZOH, Tustin, fractional input delay.
#include "numerics/design/discretize.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "rt/core/error.hpp"
#include "numerics/design/interconnect.hpp"

namespace amb::design {
namespace {

StateSpace first_order_lag(double a) {
  return StateSpace{Mat::Constant(1, 1, -a), Mat::Constant(1, 1, a), Mat::Constant(1, 1, 1.0),
                    Mat::Zero(1, 1), {}, {}};
}

TEST(Zoh, DoubleIntegrator) {
  // Ad = [1 T; 0 1], Bd = [T^2/2; T] exactly (nilpotent A: the series ends).
  StateSpace s{Mat(2, 2), Mat(2, 1), Mat(1, 2), Mat::Zero(1, 1), {}, {}};
  s.A << 0, 1, 0, 0;
  s.B << 0, 1;
  s.C << 1, 0;
  const double T = 1e-3;
  const auto d = c2d_zoh(s, T);
  // Pade scaling-and-squaring of a nilpotent matrix: exact up to rounding.
  EXPECT_NEAR(d.A(0, 0), 1.0, 1e-15);
  EXPECT_NEAR(d.A(0, 1), T, 1e-18);
  EXPECT_NEAR(d.A(1, 0), 0.0, 1e-18);
  EXPECT_NEAR(d.A(1, 1), 1.0, 1e-15);
  EXPECT_NEAR(d.B(0, 0), T * T / 2, 1e-20);
  EXPECT_NEAR(d.B(1, 0), T, 1e-18);
  EXPECT_DOUBLE_EQ(d.ts_s, T);
}

TEST(Tustin, PoleMapping) {
  // Each continuous pole s maps to z = (1 + sT/2) / (1 - sT/2).
  StateSpace s{Mat(3, 3), Mat(3, 1), Mat(1, 3), Mat::Zero(1, 1), {}, {}};
  s.A << -1, 2, 0, -2, -1, 0, 0, 0, -5;
  s.B << 1, 0, 1;
  s.C << 1, 1, 1;
  const double T = 0.01;
  const auto d = c2d_tustin(s, T);
  Eigen::EigenSolver<Mat> ec(s.A), ed(d.A);
  for (Eigen::Index i = 0; i < 3; ++i) {
    const cdouble p = ec.eigenvalues()(i);
    const cdouble z = (1.0 + p * T / 2.0) / (1.0 - p * T / 2.0);
    double best = 1e9;
    for (Eigen::Index j = 0; j < 3; ++j) best = std::min(best, std::abs(ed.eigenvalues()(j) - z));
    EXPECT_LE(best, 1e-13);  // O(1) eigenvalues of a 3x3: rounding only
  }
}

TEST(Tustin, FrequencyResponseAndPrewarp) {
  // Gd(e^{jwT}) = G(j c tan(wT/2)), c = 2/T, or w_p/tan(w_p T/2) when prewarped:
  // then Gd(e^{j w_p T}) = G(j w_p) exactly.
  StateSpace s{Mat(2, 2), Mat(2, 1), Mat(1, 2), Mat::Constant(1, 1, 0.1), {}, {}};
  const double wn = 2 * kPi * 300, z = 0.02;
  s.A << 0, 1, -wn * wn, -2 * z * wn;
  s.B << 0, wn * wn;
  s.C << 1, 0;
  const double T = 1e-4;
  const auto dp = c2d_tustin(s, T, wn);
  const Vec w = Vec::Constant(1, wn);
  const CMat gc = frequency_response(s, w)[0];
  const CMat gd = frequency_response(dp, w)[0];
  // resonance peak |G| ~ 25: 1e-9 relative covers rounding of the solves
  EXPECT_LE(std::abs(gc(0, 0) - gd(0, 0)), 1e-9 * std::abs(gc(0, 0)));
  const auto d = c2d_tustin(s, T);
  const double wt = 2 * kPi * 1000;
  const CMat g1 = frequency_response(d, Vec::Constant(1, wt))[0];
  const CMat g2 = frequency_response(s, Vec::Constant(1, 2 / T * std::tan(wt * T / 2)))[0];
  EXPECT_LE(std::abs(g1(0, 0) - g2(0, 0)), 1e-10 * std::abs(g2(0, 0)));
  EXPECT_THROW(c2d_tustin(s, T, kPi / T), ConfigError);
}

// Analytic modified z-transform of G(s) = a/(s+a) e^{-s tau}, tau = d T + f,
// m = 1 - f/T (Franklin/Powell): H(z) = z^-d [(1 - e^{-a m T}) z + (e^{-a m T} - e^{-a T})]
//                                        / (z (z - e^{-a T})) ; for f = 0 the
// bracket reduces to (1 - e^{-aT}) z and H = z^-d (1 - e^{-aT}) / (z - e^{-aT}).
cdouble modified_z(double a, double T, int d, double f, cdouble z) {
  const double m = 1.0 - f / T;
  const double e = std::exp(-a * T), em = std::exp(-a * m * T);
  return std::pow(z, -d) * ((1.0 - em) * z + (em - e)) / (z * (z - e));
}

TEST(ZohDelay, FractionalDelayMatchesModifiedZTransform) {
  const double a = 300.0, T = 1e-4;
  for (double tau : {0.3e-4, 1.0e-4, 1.45e-4, 2.7e-4}) {
    const auto d = c2d_zoh_delay(first_order_lag(a), T, tau);
    const int dd = static_cast<int>(std::floor(tau / T + 1e-9));
    const double f = tau - dd * T < 1e-12 * T ? 0.0 : tau - dd * T;
    HessenbergEvaluator ev(d.A, d.B, d.C, d.D);
    for (double w : {10.0, 700.0, 5000.0, 25000.0}) {
      const cdouble z = std::polar(1.0, w * T);
      const cdouble h = ev.at(z)(0, 0);
      const cdouble ref = modified_z(a, T, dd, f, z);
      // exponentials of O(0.03) arguments: rounding level, 1e-12 relative
      EXPECT_LE(std::abs(h - ref), 1e-12 * std::abs(ref)) << "tau " << tau << " w " << w;
    }
    // state count: nd = d + (f > 0) delayed input samples
    EXPECT_EQ(d.A.rows(), 1 + dd + (f > 0 ? 1 : 0));
  }
}

TEST(ZohDelay, ZeroDelayIsZoh) {
  const auto a = c2d_zoh_delay(first_order_lag(5.0), 0.01, 0.0);
  const auto b = c2d_zoh(first_order_lag(5.0), 0.01);
  EXPECT_LE((a.A - b.A).norm(), 1e-16);
  EXPECT_THROW(c2d_zoh_delay(first_order_lag(5.0), 0.01, -1.0), ConfigError);
  try {
    c2d_zoh(first_order_lag(5.0), 0.0);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/ts_s");
  }
}

}  // namespace
}  // namespace amb::design
