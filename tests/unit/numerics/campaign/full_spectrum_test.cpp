// The full spectrum against orbits whose answer is known without the code:
// a circle turning one way puts all its energy on one side of zero.
#include "numerics/campaign/full_spectrum.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "rt/core/units.hpp"

namespace amb::campaign {
namespace {

// r e^{+-j w t} over `revs` whole revolutions of n samples at fs.
void circle(double r, int revs, int n, double sign, std::vector<double>& x, std::vector<double>& y) {
  x.assign(static_cast<size_t>(n), 0.0);
  y.assign(static_cast<size_t>(n), 0.0);
  for (int i = 0; i < n; ++i) {
    const double th = 2 * kPi * revs * i / n;
    x[static_cast<size_t>(i)] = r * std::cos(th);
    y[static_cast<size_t>(i)] = sign * r * std::sin(th);
  }
}

struct Sides {
  double negative = 0, positive = 0, peak = 0;
  int peak_k = 0;
};

Sides sides(const std::vector<double>& a, int bins) {
  Sides s;
  for (int k = -bins; k <= bins; ++k) {
    const double v = a[static_cast<size_t>(k + bins)];
    (k < 0 ? s.negative : s.positive) += v * v;
    if (v > s.peak) { s.peak = v; s.peak_k = k; }
  }
  return s;
}

TEST(FullSpectrum, AForwardCircleHasItsEnergyOnThePositiveSideOnly) {
  std::vector<double> x, y;
  circle(1e-5, 4, 500, +1, x, y);  // 4 revolutions in 50 ms at 10 kHz: 80 Hz
  double df = 0;
  int bins = 0;
  const auto a = full_spectrum_amplitudes(x, y, 10000, 1000, &df, &bins);
  EXPECT_DOUBLE_EQ(df, 20.0);
  EXPECT_EQ(bins, 50);
  const Sides s = sides(a, bins);
  EXPECT_LT(std::sqrt(s.negative), 1e-12 * std::sqrt(s.positive));
  EXPECT_EQ(s.peak_k, 4);
  EXPECT_NEAR(s.peak, 1e-5, 1e-17);  // |Z| / sum(w) on the bin: the radius
  EXPECT_NEAR(a[static_cast<size_t>(bins + 3)], 0.5e-5, 1e-17);  // Hann's neighbours: r/2
}

TEST(FullSpectrum, ABackwardCircleHasItsEnergyOnTheNegativeSideOnly) {
  std::vector<double> x, y;
  circle(2e-6, 7, 512, -1, x, y);
  double df = 0;
  int bins = 0;
  const auto a = full_spectrum_amplitudes(x, y, 10000, 5000, &df, &bins);
  EXPECT_EQ(bins, 255);  // N/2 - 1 at most
  const Sides s = sides(a, bins);
  EXPECT_LT(std::sqrt(s.positive), 1e-12 * std::sqrt(s.negative));
  EXPECT_EQ(s.peak_k, -7);
  EXPECT_NEAR(s.peak, 2e-6, 1e-18);
}

TEST(FullSpectrum, AnEllipseSplitsIntoItsForwardAndBackwardCircles) {
  // x = a cos, y = b sin: forward (a + b) / 2, backward (a - b) / 2
  std::vector<double> x, y;
  circle(1.0, 5, 400, +1, x, y);
  for (auto& v : y) v *= 0.5;
  double df = 0;
  int bins = 0;
  const auto a = full_spectrum_amplitudes(x, y, 8000, 1000, &df, &bins);
  EXPECT_NEAR(a[static_cast<size_t>(bins + 5)], 0.75, 1e-12);
  EXPECT_NEAR(a[static_cast<size_t>(bins - 5)], 0.25, 1e-12);
}

TEST(FullSpectrum, RefusesBadInput) {
  EXPECT_THROW(full_spectrum({1, 2, 3}, {1, 2, 3}, 100, 10), std::invalid_argument);
  EXPECT_THROW(full_spectrum({1, 2, 3, 4}, {1, 2, 3}, 100, 10), std::invalid_argument);
  EXPECT_THROW(full_spectrum({1, 2, 3, 4}, {1, 2, 3, 4}, 0, 10), std::invalid_argument);
  const FullSpectrum s = full_spectrum({1, 2, 3, 4, 5, 6}, {0, 0, 0, 0, 0, 0}, 100, 1e9);
  EXPECT_EQ(s.bins, 2);
  EXPECT_EQ(s.amplitude_m.size(), 5u);
}

}  // namespace
}  // namespace amb::campaign
