// The weighted least squares and its statistics on problems whose answer is
// known in closed form (a straight line: the textbook OLS formulas).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "numerics/calibration/least_squares.hpp"

namespace amb::calibration {
namespace {

struct Line {
  std::vector<double> t, y;
  double sigma = 1;
};

Line noisy_line(double a, double b, double sigma, int m, std::mt19937& rng) {
  std::normal_distribution<double> noise(0.0, sigma);
  Line l;
  l.sigma = sigma;
  for (int i = 0; i < m; ++i) {
    l.t.push_back(i);
    l.y.push_back(a + b * i + noise(rng));
  }
  return l;
}

LeastSquaresFit fit_line(const Line& l) {
  LeastSquaresProblem p;
  p.residuals = [&l](const Vec& x) {
    Vec r(static_cast<Eigen::Index>(l.t.size()));
    for (size_t i = 0; i < l.t.size(); ++i) r(static_cast<Eigen::Index>(i)) = (x(0) + x(1) * l.t[i] - l.y[i]) / l.sigma;
    return r;
  };
  p.x0 = Vec::Zero(2);
  p.lower = Vec::Constant(2, -100);
  p.upper = Vec::Constant(2, 100);
  return solve_least_squares(p);
}

// Against the closed form: b = Sty / Stt, a = ybar - b tbar, s^2 = SSR / (m - 2)
// (in y units), SE(b) = s / sqrt(Stt), SE(a) = s sqrt(1/m + tbar^2 / Stt).
// The problem is linear, so LM lands on the exact solution and the
// forward-difference Jacobian is exact up to rounding: 1e-6 relative.
TEST(LeastSquares, LineFitMatchesTheClosedFormEstimatesAndStandardErrors) {
  std::mt19937 rng(7);
  const Line l = noisy_line(2.0, 0.5, 0.3, 12, rng);
  const auto fit = fit_line(l);
  const auto st = analyse_fit(fit.J, fit.r, true);
  const double m = 12, tbar = 5.5;
  double stt = 0, sty = 0, ybar = 0;
  for (double y : l.y) ybar += y / m;
  for (size_t i = 0; i < l.t.size(); ++i) {
    stt += (l.t[i] - tbar) * (l.t[i] - tbar);
    sty += (l.t[i] - tbar) * (l.y[i] - ybar);
  }
  const double b = sty / stt, a = ybar - b * tbar;
  double ssr = 0;
  for (size_t i = 0; i < l.t.size(); ++i) ssr += std::pow(l.y[i] - a - b * l.t[i], 2);
  const double s = std::sqrt(ssr / (m - 2));
  EXPECT_NEAR(fit.x(0), a, 1e-6 * std::abs(a));
  EXPECT_NEAR(fit.x(1), b, 1e-6 * std::abs(b));
  EXPECT_EQ(st.variance, VarianceSource::kResiduals);
  EXPECT_EQ(st.dof, 10);
  EXPECT_NEAR(std::sqrt(st.covariance(1, 1)), s / std::sqrt(stt), 1e-6 * s / std::sqrt(stt));
  EXPECT_NEAR(std::sqrt(st.covariance(0, 0)), s * std::sqrt(1 / m + tbar * tbar / stt), 1e-6);
  // corr(a, b) = -tbar / sqrt(tbar^2 + Stt / m) for OLS.
  EXPECT_NEAR(st.correlation(0, 1), -tbar / std::sqrt(tbar * tbar + stt / m), 1e-6);
  EXPECT_DOUBLE_EQ(st.quantile95, 2.228);  // t(0.975, 10)
}

// Coverage: with noise of known sigma, the reported 95 % interval must
// contain the true slope in 95 % of repetitions. 2000 repetitions: binomial
// standard deviation sqrt(0.95 * 0.05 / 2000) = 0.0049, so +-0.015 is 3 sd.
// With only 6 points (4 dof) the normal 1.96 would cover ~88 %: this checks
// the Student t quantile too. Also the mean reported sigma of b against the
// true sigma / sqrt(Stt) (E[s] = c4 sigma, c4(4 dof) = 0.940; +-3 %).
TEST(LeastSquares, NinetyFivePercentIntervalsCoverTheTruthNinetyFivePercentOfTheTime) {
  std::mt19937 rng(19);
  const double truth = 0.5, sigma = 0.2, stt = 17.5;  // t = 0..5
  int covered = 0, n = 2000;
  double mean_sigma = 0;
  for (int k = 0; k < n; ++k) {
    const Line l = noisy_line(1.0, truth, sigma, 6, rng);
    const auto fit = fit_line(l);
    const auto st = analyse_fit(fit.J, fit.r, true);
    const double se = std::sqrt(st.covariance(1, 1));
    mean_sigma += se / n;
    if (std::abs(fit.x(1) - truth) <= st.quantile95 * se) ++covered;
  }
  EXPECT_NEAR(static_cast<double>(covered) / n, 0.95, 0.015);
  EXPECT_NEAR(mean_sigma / (sigma / std::sqrt(stt)), 0.940, 0.03);
}

// One unknown the data do not touch: a zero Jacobian column is an
// undetermined direction, the other parameter stays determined.
TEST(LeastSquares, AColumnOfZerosIsUndetermined) {
  Mat J(3, 2);
  J << 1, 0, 2, 0, 3, 0;
  const auto st = analyse_fit(J, Vec::Constant(3, 0.1), false);
  ASSERT_EQ(st.undetermined_directions.size(), 1u);
  EXPECT_TRUE(st.determined[0]);
  EXPECT_FALSE(st.determined[1]);
  EXPECT_TRUE(std::isfinite(st.covariance(0, 0)));
  EXPECT_TRUE(std::isnan(st.covariance(1, 1)));
}

TEST(LeastSquares, StudentQuantilesMatchTables) {
  EXPECT_DOUBLE_EQ(student_t975(1), 12.706);
  EXPECT_DOUBLE_EQ(student_t975(5), 2.571);
  EXPECT_NEAR(student_t975(50), 2.0086, 1e-3);   // tables: 2.0086
  EXPECT_NEAR(student_t975(100), 1.9840, 1e-3);  // 1.9840
  EXPECT_NEAR(student_t975(100000), 1.96, 1e-3);
}

}  // namespace
}  // namespace amb::calibration
