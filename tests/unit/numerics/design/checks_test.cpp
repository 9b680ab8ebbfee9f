// Loop checks: stability, margins of a textbook loop, analytic sensitivity.
#include "numerics/design/checks.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "rt/core/error.hpp"
#include "numerics/design/discretize.hpp"
#include "numerics/design/interconnect.hpp"

namespace amb::design {
namespace {

DiscreteStateSpace integrator_plant(double ts) {
  // y[k] = sum u: P(z) = 1/(z - 1)
  return DiscreteStateSpace{Mat::Constant(1, 1, 1.0), Mat::Constant(1, 1, 1.0),
                            Mat::Constant(1, 1, 1.0), Mat::Zero(1, 1), ts, {}, {}};
}

TEST(Checks, UnstableLoopReportedWithItsPole) {
  // P = 1/(z-1), u = -k y: closed-loop pole z = 1 - k; k = 2.5 -> z = -1.5.
  const auto P = integrator_plant(1e-3);
  const auto K = static_gain(Mat::Constant(1, 1, 2.5), 1e-3);
  const auto r = closed_loop_stability(P, K);
  EXPECT_FALSE(r.stable);
  ASSERT_EQ(r.unstable_poles.size(), 1);
  EXPECT_NEAR(r.unstable_poles(0).real(), -1.5, 1e-14);
  EXPECT_NEAR(r.max_modulus, 1.5, 1e-14);
  const auto ok = closed_loop_stability(P, static_gain(Mat::Constant(1, 1, 0.5), 1e-3));
  EXPECT_TRUE(ok.stable);
  EXPECT_NEAR(ok.poles(0).real(), 0.5, 1e-14);
}

TEST(Checks, SensitivityPeakOfIntegratorLoopIsAtNyquist) {
  // S = (z-1)/(z-p), p = 1-k. |S|^2 = (2-2c)/(1+p^2-2pc), c = cos(wT), is
  // decreasing in c, so the peak is at c = -1 (Nyquist): |S| = 2/(1+p) = 2/(2-k).
  const double T = 1e-3;
  for (double k : {0.4, 1.2, 1.6}) {
    const auto s = sensitivity_peaks(integrator_plant(T), static_gain(Mat::Constant(1, 1, k), T));
    ASSERT_EQ(s.size(), 1u);
    EXPECT_NEAR(s[0].peak, 2.0 / (2.0 - k), 1e-9 * 2.0 / (2.0 - k));
    EXPECT_NEAR(s[0].freq_rad_s, kPi / T, 1e-6 * kPi / T);
    EXPECT_EQ(s[0].zone, iso14839_zone(2.0 / (2.0 - k)));
  }
}

TEST(Checks, SensitivityPeakWithOneSampleDelay) {
  // P = 1/(z(z-1)) (integrator + 1 sample delay), K = k:
  // S(z) = z(z-1)/(z^2 - z + k). Peak from a 400k-point brute-force sweep of
  // the closed form (max error of the sweep ~ (pi/4e5)^2 * curvature, < 1e-6).
  const double T = 1e-4, k = 0.3;
  DiscreteStateSpace P{Mat(2, 2), Mat(2, 1), Mat(1, 2), Mat::Zero(1, 1), T, {}, {}};
  P.A << 1, 1, 0, 0;  // x1: integrator state, x2: u[k-1]
  P.B << 0, 1;
  P.C << 1, 0;
  double best = 0, wbest = 0;
  for (int i = 1; i <= 400000; ++i) {
    const double th = kPi * i / 400000.0;
    const cdouble z = std::polar(1.0, th);
    const double m = std::abs(z * (z - 1.0) / (z * z - z + k));
    if (m > best) { best = m; wbest = th / T; }
  }
  const auto s = sensitivity_peaks(P, static_gain(Mat::Constant(1, 1, k), T));
  EXPECT_NEAR(s[0].peak, best, 1e-6 * best);
  EXPECT_NEAR(s[0].freq_rad_s, wbest, 1e-3 * wbest);
}

TEST(Checks, TextbookMarginsGainMarginSixOverK) {
  // L(s) = k / (s (s+1)(s+2)): phase crossover at w = sqrt(2), |L| = k/6 there,
  // so GM = 6/k. Finely discretised (T = 1 ms, ZOH adds w T/2 = 0.7 mrad of
  // lag at sqrt(2)), so 1% is generous for the discretisation error.
  const double k = 2.0, T = 1e-3;
  StateSpace p{Mat(3, 3), Mat(3, 1), Mat(1, 3), Mat::Zero(1, 1), {}, {}};
  p.A << 0, 1, 0, 0, 0, 1, 0, -2, -3;  // s^3 + 3 s^2 + 2 s
  p.B << 0, 0, 1;
  p.C << 1, 0, 0;
  const auto P = c2d_zoh(p, T);
  const auto K = static_gain(Mat::Constant(1, 1, k), T);
  CheckOptions o;
  o.w_min_rad_s = 0.01;
  const auto m = loop_margins(P, K, o);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_NEAR(m[0].gain_margin, 6.0 / k, 0.01 * 6.0 / k);
  EXPECT_NEAR(m[0].gain_margin_freq_rad_s, std::sqrt(2.0), 0.01 * std::sqrt(2.0));
  // phase margin from the continuous closed form: |L(jw)| = 1 solved by
  // bisection here, PM = 180 - 90 - atan(w) - atan(w/2) [deg]
  double lo = 0.01, hi = 10;
  for (int i = 0; i < 200; ++i) {
    const double w = 0.5 * (lo + hi);
    const double mag = k / (w * std::sqrt(1 + w * w) * std::sqrt(4 + w * w));
    (mag > 1 ? lo : hi) = w;
  }
  const double wc = 0.5 * (lo + hi);
  const double pm = 90.0 - (std::atan(wc) + std::atan(wc / 2)) * 180 / kPi;
  EXPECT_NEAR(m[0].phase_margin_freq_rad_s, wc, 0.01 * wc);
  EXPECT_NEAR(m[0].phase_margin_deg, pm, 0.01 * pm);
  const auto st = closed_loop_stability(P, K);
  EXPECT_TRUE(st.stable);
  // at k = 7 > 6 the loop is unstable and the checker says so
  EXPECT_FALSE(closed_loop_stability(P, static_gain(Mat::Constant(1, 1, 7.0), T)).stable);
}

TEST(Checks, LoopAtATimeMatchesSisoWhenDecoupled) {
  // two identical decoupled loops: each broken loop equals the SISO loop
  const double T = 1e-3;
  StateSpace p{Mat(3, 3), Mat(3, 1), Mat(1, 3), Mat::Zero(1, 1), {}, {}};
  p.A << 0, 1, 0, 0, 0, 1, 0, -2, -3;
  p.B << 0, 0, 1;
  p.C << 1, 0, 0;
  const auto P1 = c2d_zoh(p, T);
  const auto P2 = append(P1, P1);
  const auto K2 = static_gain(Mat::Identity(2, 2) * 1.5, T);
  CheckOptions o;
  o.w_min_rad_s = 0.01;
  const auto m2 = loop_margins(P2, K2, o);
  const auto m1 = loop_margins(P1, static_gain(Mat::Constant(1, 1, 1.5), T), o);
  ASSERT_EQ(m2.size(), 2u);
  EXPECT_NEAR(m2[1].gain_margin, m1[0].gain_margin, 1e-9 * m1[0].gain_margin);
  EXPECT_NEAR(m2[0].phase_margin_deg, m1[0].phase_margin_deg, 1e-7);
  const auto s = sensitivity_peaks(P2, K2);
  EXPECT_EQ(s.size(), 2u);
}

TEST(Checks, ZonesAndMismatch) {
  EXPECT_EQ(iso14839_zone(2.99), 'A');
  EXPECT_EQ(iso14839_zone(3.0), 'B');
  EXPECT_EQ(iso14839_zone(4.5), 'C');
  EXPECT_EQ(iso14839_zone(5.0), 'D');
  const auto P = integrator_plant(1e-3);
  EXPECT_THROW(closed_loop_stability(P, static_gain(Mat::Ones(2, 1), 1e-3)), ConfigError);
  EXPECT_THROW(closed_loop_stability(P, static_gain(Mat::Ones(1, 1), 2e-3)), ConfigError);
}

}  // namespace
}  // namespace amb::design
