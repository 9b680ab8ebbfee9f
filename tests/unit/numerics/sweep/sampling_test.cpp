#include "numerics/sweep/sampling.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "rt/core/error.hpp"

using namespace amb::sweep;

TEST(Sampling, UniformIsAPureFunctionOfItsCountersAndInTheOpenInterval) {
  EXPECT_EQ(uniform01(7, 731, 2, 0), uniform01(7, 731, 2, 0));
  EXPECT_NE(uniform01(7, 731, 2, 0), uniform01(7, 732, 2, 0));
  EXPECT_NE(uniform01(7, 731, 2, 0), uniform01(8, 731, 2, 0));
  EXPECT_NE(uniform01(7, 731, 2, 0), uniform01(7, 731, 3, 0));
  double sum = 0;
  for (int i = 0; i < 100000; ++i) {
    const double u = uniform01(1, static_cast<std::uint64_t>(i), 0, 0);
    ASSERT_GT(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
  }
  EXPECT_NEAR(sum / 100000, 0.5, 3 * std::sqrt(1.0 / 12 / 100000));  // 3 sigma of the mean
}

TEST(Sampling, NormalQuantileMatchesTabulatedValues) {
  // Abramowitz & Stegun 26.2: z_0.975 = 1.959963984540054, Phi(1) = 0.8413447460685429.
  EXPECT_NEAR(normal_quantile(0.975), 1.959963984540054, 1e-13);
  EXPECT_NEAR(normal_quantile(0.8413447460685429), 1.0, 1e-13);
  EXPECT_NEAR(normal_quantile(1e-10), -6.361340902404056, 1e-9);
  EXPECT_NEAR(normal_quantile(0.5), 0.0, 1e-15);
  EXPECT_THROW(normal_quantile(0.0), amb::NumericError);
}

TEST(Sampling, TruncatedNormalHasTheQuantilesOfTheTruncatedLaw) {
  // N(10, 1) truncated to its 95 % interval: the quantile q of the truncated
  // law is Phi^-1(0.025 + 0.95 q); at q = 0.25 that is Phi^-1(0.2625) = -0.6356
  // (tables: Phi(0.63) = 0.7357, Phi(0.64) = 0.7389, interpolated).
  Distribution d{DistributionKind::kTruncatedNormal, 10.0, 1.0, 10.0 - 1.959964, 10.0 + 1.959964};
  EXPECT_NEAR(quantile(d, 0.25), 10.0 - 0.6356, 2e-4);
  EXPECT_NEAR(quantile(d, 0.5), 10.0, 1e-12);
  std::vector<double> x;
  for (int i = 0; i < 200000; ++i) x.push_back(quantile(d, uniform01(3, static_cast<std::uint64_t>(i), 0, 0)));
  std::sort(x.begin(), x.end());
  EXPECT_GE(x.front(), d.low);
  EXPECT_LE(x.back(), d.high);
  EXPECT_NEAR(x[50000], 10.0 - 0.6356, 0.01);
  EXPECT_NEAR(x[150000], 10.0 + 0.6356, 0.01);
  EXPECT_LT(x.front(), d.low + 0.01);  // the tails reach the bounds
}

TEST(Sampling, NormalDrawsHaveTheirMeanAndStandardDeviation) {
  Distribution d{DistributionKind::kNormal, 2.0, 0.5, 0, 0};
  double s = 0, s2 = 0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const double v = quantile(d, uniform01(9, static_cast<std::uint64_t>(i), 1, 0));
    s += v;
    s2 += v * v;
  }
  const double mean = s / n, sd = std::sqrt(s2 / n - mean * mean);
  EXPECT_NEAR(mean, 2.0, 4 * 0.5 / std::sqrt(n));
  EXPECT_NEAR(sd, 0.5, 0.005);
}

TEST(Sampling, LatinHypercubePutsOneSampleInEveryStratumOfEveryParameter) {
  const std::size_t n = 97, p = 4;
  const auto strata = latin_hypercube_strata(5, n, p);
  ASSERT_EQ(strata.size(), p);
  for (const auto& col : strata) {
    std::set<std::uint32_t> seen(col.begin(), col.end());
    EXPECT_EQ(seen.size(), n);
    EXPECT_EQ(*seen.rbegin(), n - 1);
  }
  EXPECT_NE(strata[0], strata[1]);                   // the columns are shuffled independently
  EXPECT_EQ(strata, latin_hypercube_strata(5, n, p));  // and reproducibly
  EXPECT_NE(strata, latin_hypercube_strata(6, n, p));
}

TEST(Sampling, GridIndicesRunTheLastDimensionFastest) {
  const std::vector<std::size_t> counts = {2, 3};
  EXPECT_EQ(grid_indices(0, counts), (std::vector<std::size_t>{0, 0}));
  EXPECT_EQ(grid_indices(1, counts), (std::vector<std::size_t>{0, 1}));
  EXPECT_EQ(grid_indices(3, counts), (std::vector<std::size_t>{1, 0}));
  EXPECT_EQ(grid_indices(5, counts), (std::vector<std::size_t>{1, 2}));
}

TEST(Sampling, SpearmanIsOneOnAMonotoneRelationAndMatchesTheTextbookFormula) {
  std::vector<double> x, y, z;
  for (int i = 0; i < 50; ++i) {
    x.push_back(std::sin(i * 1.7));  // scrambled order
    y.push_back(std::exp(3 * x.back()));
    z.push_back(-std::pow(x.back(), 3));
  }
  EXPECT_NEAR(spearman(x, y), 1.0, 1e-15);
  EXPECT_NEAR(spearman(x, z), -1.0, 1e-15);
  // rho = 1 - 6 sum d^2 / (n (n^2 - 1)) = 1 - 6 * 4 / 120 = 0.8 (no ties).
  EXPECT_NEAR(spearman({1, 2, 3, 4, 5}, {2, 1, 4, 3, 5}), 0.8, 1e-15);
  // Ties get average ranks: x ranks 1.5 1.5 3 4, y ranks 1 2 3 4 -> r = 0.9486833.
  EXPECT_NEAR(spearman({1, 1, 2, 3}, {1, 2, 3, 4}), 3 / std::sqrt(10.0), 1e-14);
  EXPECT_TRUE(std::isnan(spearman({1, 1, 1}, {1, 2, 3})));
}

TEST(Sampling, ParetoFrontKeepsTheNonDominatedPoints) {
  // (1,5) (2,2) (3,1) non-dominated; (3,3) dominated by (2,2); (4,NaN) excluded.
  const std::vector<std::vector<double>> obj = {{1, 2, 3, 3, 4}, {5, 2, 1, 3, std::nan("")}};
  EXPECT_EQ(pareto_front(obj), (std::vector<std::size_t>{0, 1, 2}));
}
