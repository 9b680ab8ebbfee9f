// The sensor/actuator chain pieces: seeded noise, ADC quantisation, DAC
// clipping, the delay ring buffer and the delay split.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "rt/plant/sensor_actuator.hpp"

namespace amb::plant {
namespace {

TEST(SensorNoise, SameSeedSameSequenceAndRms) {
  SensorNoise a(1e-6, 42), b(1e-6, 42), c(1e-6, 43);
  std::vector<double> xa, xb;
  double sum2 = 0;
  bool differs = false;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    xa.push_back(a());
    xb.push_back(b());
    differs = differs || c() != xa.back();
    sum2 += xa.back() * xa.back();
  }
  EXPECT_EQ(xa, xb);
  EXPECT_TRUE(differs);
  // rms estimate of a Gaussian from n samples has relative std 1/sqrt(2n) = 0.5 %; 3 % is 6 sigma.
  EXPECT_NEAR(std::sqrt(sum2 / n), 1e-6, 0.03e-6);
  a.reseed(42);
  EXPECT_EQ(a(), xb.front());
  SensorNoise off(0.0, 1);
  EXPECT_EQ(off(), 0.0);
}

TEST(Adc, QuantisationStepIsExactAndCodesClamp) {
  const double range = 0.5e-3;
  const Adc adc(12, range);
  EXPECT_EQ(adc.step(), 2 * range / 4096.0);  // exact: a power-of-two division
  const double q = adc.step();
  for (double x = -range; x < range - 0.5 * q; x += range / 997) {  // above: the top code clamps
    const double y = adc(x);
    const double code = adc.code(x);
    EXPECT_EQ(code, std::nearbyint(code));  // an integer code
    EXPECT_EQ(y, code * q);                 // and exactly code steps
    EXPECT_LE(std::abs(y - x), 0.5 * q * (1 + 1e-12));
  }
  EXPECT_EQ(adc.code(3.49 * q), 3.0);
  EXPECT_EQ(adc.code(3.51 * q), 4.0);
  EXPECT_EQ(adc.code(-3.51 * q), -4.0);
  EXPECT_EQ(adc(1.0), 2047 * q);   // top code
  EXPECT_EQ(adc(-1.0), -2048 * q); // bottom code
  EXPECT_EQ(Adc()(1.234e-4), 1.234e-4);  // 0 bits: identity
  EXPECT_TRUE(std::isnan(adc(std::nan(""))));
}

TEST(Dac, SaturationClipsAndReports) {
  std::array<double, kMaxChannels> u{0.5, -2.5, 3.0, -0.1};
  EXPECT_TRUE(saturate(u, 2.0));
  EXPECT_EQ(u, (std::array<double, kMaxChannels>{0.5, -2.0, 2.0, -0.1}));
  EXPECT_FALSE(saturate(u, 2.0));
}

TEST(DelayLine, HoldsTheLatestWriteAtOrBeforeATick) {
  DelayLine d;
  EXPECT_EQ(d.at(0)[0], 0.0);  // before any write
  d.write(0, {1, 0, 0, 0});
  d.write(1, {2, 0, 0, 0});
  d.write(4, {5, 0, 0, 0});  // ticks 2, 3 skipped: hold 2
  EXPECT_EQ(d.at(-1)[0], 0.0);
  EXPECT_EQ(d.at(0)[0], 1.0);
  EXPECT_EQ(d.at(1)[0], 2.0);
  EXPECT_EQ(d.at(3)[0], 2.0);
  EXPECT_EQ(d.at(4)[0], 5.0);
  EXPECT_EQ(d.at(10)[0], 5.0);
  d.write(4, {6, 0, 0, 0});  // rewrite of the same tick
  EXPECT_EQ(d.at(4)[0], 6.0);
  for (int k = 5; k < 300; ++k) d.write(k, {static_cast<double>(k), 0, 0, 0});
  EXPECT_EQ(d.at(299 - kMaxDelaySamples)[0], 299.0 - kMaxDelaySamples);
}

TEST(DelaySplit, WholeAndFractionalSamples) {
  const auto a = split_delay(150e-6, 1e-4);
  EXPECT_EQ(a.whole, 1);
  EXPECT_NEAR(a.fraction, 0.5, 1e-12);
  const auto b = split_delay(200e-6, 1e-4);  // 2 samples, not 1.999...
  EXPECT_EQ(b.whole, 2);
  EXPECT_EQ(b.fraction, 0.0);
  EXPECT_THROW(split_delay(-1e-6, 1e-4), ConfigError);
  EXPECT_THROW(split_delay(1.0, 1e-4), ConfigError);
}

}  // namespace
}  // namespace amb::plant
