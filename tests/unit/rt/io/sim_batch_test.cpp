// SimBatch against SimBackend: each lane, driven by its own PD with its own
// excitation and noise seed, reads what a SimBackend of the same rig reads
// under the same commands -- the reference being SimBackend, the backend of
// the live simulated rig. Agreement to rounding: the modal plant's 1e-11 of
// the largest reading (rt/plant/modal_plant_test.cpp says why that size;
// measured 1.4e-13 of it, currents 1.9e-14 A);
// the noise is bit for bit the same draw (same generator, same seed, same
// order), so it cancels exactly in the difference.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "numerics/model/presets.hpp"
#include "rt/core/error.hpp"
#include "rt/io/sim_batch.hpp"
#include "tests/support/counting_allocator.hpp"

namespace amb::io {
namespace {

struct Pd {
  double kp, kd, a, ts = 1e-4;
  std::array<double, 4> y_prev{}, v{};
  Pd() {
    const auto fem = model::assemble(model::paper_rig());
    kp = (1e5 + fem.amb_kx_n_m[0]) / fem.amb_ki_n_a[0];
    kd = 100.0 / fem.amb_ki_n_a[0];
    a = std::exp(-2 * kPi * 1500.0 * ts);
  }
  loop::CurrentFrame step(const loop::SensorFrame& f) {
    loop::CurrentFrame c;
    for (size_t k = 0; k < 4; ++k) {
      v[k] = a * v[k] + (1 - a) * (f.displacement_m[k] - y_prev[k]) / ts;
      y_prev[k] = f.displacement_m[k];
      c.current_A[k] = -(kp * f.displacement_m[k] + kd * v[k]);
    }
    return c;
  }
};

SimBackendConfig rig() {
  SimBackendConfig c;
  c.rotor = model::paper_rig();
  c.plant.max_speed_rpm = 25;
  c.chain.amplifier_bandwidth_hz = 1500;
  c.chain.sensor_bandwidth_hz = 5000;
  c.chain.delay_s = 1.3e-4;  // one whole sample and a fraction
  c.chain.noise_rms_m = 0.5e-6;
  // No ADC here: with one, the two copies' sub-LSB rounding differences are
  // invisible to the feedback and grow as the open-loop (unstable) plant
  // until a code flips (~600 ticks, measured), after which the loops differ
  // by an LSB of dither. That is quantised feedback, not the plant; the ADC
  // itself is the same object in both (sensor_actuator.hpp).
  c.chain.dac_limit_A = 2.0;
  c.speed.source = plant::SpeedProfileConfig::Source::kCommand;
  return c;
}

double excitation(int lane, int channel, int k) {
  return channel == lane % 4 ? 0.1 * std::sin(2 * kPi * (20.0 + 90.0 * lane) * 1e-4 * k) : 0.0;
}

TEST(SimBatch, EachLaneReadsWhatItsOwnSimBackendReads) {
  const int lanes = 6, ticks = 8000;
  const SimBackendConfig c = rig();
  SimBatch batch(c, lanes);
  std::vector<std::uint64_t> seeds;
  for (int b = 0; b < lanes; ++b) seeds.push_back(100 + static_cast<std::uint64_t>(b));
  batch.reset(seeds);
  std::vector<std::unique_ptr<SimBackend>> single;
  for (int b = 0; b < lanes; ++b) {
    single.push_back(std::make_unique<SimBackend>(c));
    single.back()->reset(seeds[static_cast<size_t>(b)]);
  }
  std::vector<Pd> pd_b(lanes), pd_s(lanes);
  double max_y = 0, max_diff = 0, max_i_diff = 0;
  loop::SensorFrame fb, fs;
  for (int k = 0; k < ticks; ++k) {
    const double t = k * 1e-4;
    for (int b = 0; b < lanes; ++b) {
      ASSERT_FALSE(control::is_error(batch.lane(b).read_sensors(t, fb)));
      ASSERT_FALSE(control::is_error(single[static_cast<size_t>(b)]->read_sensors(t, fs)));
      for (size_t ch = 0; ch < 4; ++ch) {
        max_y = std::max(max_y, std::abs(fs.displacement_m[ch]));
        max_diff = std::max(max_diff, std::abs(fb.displacement_m[ch] - fs.displacement_m[ch]));
        max_i_diff = std::max(max_i_diff, std::abs(fb.current_A[ch] - fs.current_A[ch]));
      }
      for (size_t m = 0; m < 6; ++m) max_diff = std::max(max_diff, std::abs(fb.monitored_m[m] - fs.monitored_m[m]));
      loop::CurrentFrame ub = pd_b[static_cast<size_t>(b)].step(fb), us = pd_s[static_cast<size_t>(b)].step(fs);
      for (int ch = 0; ch < 4; ++ch) {
        ub.current_A[static_cast<size_t>(ch)] += excitation(b, ch, k);
        us.current_A[static_cast<size_t>(ch)] += excitation(b, ch, k);
      }
      ASSERT_FALSE(control::is_error(batch.lane(b).write_currents(t, ub)));
      ASSERT_FALSE(control::is_error(single[static_cast<size_t>(b)]->write_currents(t, us)));
    }
    ASSERT_EQ(batch.advance(), loop::StepStatus::kOk);
  }
  std::printf("  %d lanes x %d ticks: max |y| %.3e, max |y_batch - y_single| %.3e, max |i diff| %.3e\n", lanes,
              ticks, max_y, max_diff, max_i_diff);
  EXPECT_GT(max_y, 1e-6);
  EXPECT_LT(max_diff, 1e-11 * max_y);
  EXPECT_LT(max_i_diff, 1e-9);
}

TEST(SimBatch, ReadsOutOfStepAndSpeedCommandsBreakTheContract) {
  SimBatch batch(rig(), 2);
  loop::SensorFrame f;
  EXPECT_EQ(batch.lane(0).read_sensors(1e-4, f), loop::StepStatus::kIoError);
  EXPECT_EQ(batch.advance(), loop::StepStatus::kIoError);
  const std::uint64_t seeds[2] = {1, 2};
  batch.reset(seeds);
  loop::CurrentFrame c;
  c.speed_command_rad_s = 50.0;
  EXPECT_EQ(batch.lane(1).write_currents(0.0, c), loop::StepStatus::kIoError);
  SimBackendConfig td = rig();
  td.touchdown_gap_m = 1e-4;
  EXPECT_FALSE(SimBatch::supports(td));
  EXPECT_THROW(SimBatch(td, 2), ConfigError);
}

TEST(SimBatch, LanesAndAdvanceDoNotAllocate) {
  ASSERT_TRUE(test::counting_allocator_installed());
  SimBatch batch(rig(), 8);
  loop::SensorFrame f;
  loop::CurrentFrame c;
  c.current_A = {0.01, 0.0, -0.01, 0.0};
  test::AllocationCounter counter;
  for (int k = 0; k < 1000; ++k) {
    for (int b = 0; b < 8; ++b) {
      (void)batch.lane(b).read_sensors(k * 1e-4, f);
      (void)batch.lane(b).write_currents(k * 1e-4, c);
    }
    if (batch.advance() != loop::StepStatus::kOk) break;
  }
  EXPECT_EQ(counter.allocations(), 0u);
  EXPECT_EQ(batch.tick(), 1000);
}

}  // namespace
}  // namespace amb::io
