// SimBackend: the timing convention of rt/loop/io_backend.hpp, the integer
// delay, seeded noise, engine selection and the zero-allocation proof of
// read_sensors/write_currents with the linear engine.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "rt/io/sim_backend.hpp"
#include "numerics/model/presets.hpp"
#include "tests/support/counting_allocator.hpp"

namespace amb::io {
namespace {

// Decentralised discrete PD on the sensors (see tests/unit/rt/plant/
// plant_test_support.hpp for how the gains were chosen: 1e5 N/m net, 100 N s/m).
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

SimBackendConfig base_config() {
  SimBackendConfig c;
  c.rotor = model::paper_rig();
  c.plant.max_speed_rpm = 3000;
  c.plant.speed_resolution_rpm = 25;
  const auto fem = model::assemble(c.rotor);
  c.plant.unbalance = {{fem.disk_nodes[0], 2e-6, 0.0}};
  return c;
}

std::vector<loop::SensorFrame> run(SimBackend& b, int ticks, bool closed_loop, double pulse_A = 0.0) {
  Pd pd;
  std::vector<loop::SensorFrame> out;
  loop::SensorFrame f;
  for (int k = 0; k < ticks; ++k) {
    const double t = k * 1e-4;
    EXPECT_FALSE(control::is_error(b.read_sensors(t, f)));
    out.push_back(f);
    loop::CurrentFrame c = closed_loop ? pd.step(f) : loop::CurrentFrame{};
    if (k == 3) c.current_A[0] += pulse_A;
    EXPECT_FALSE(control::is_error(b.write_currents(t, c)));
  }
  return out;
}

TEST(SimBackend, IntegerDelayShiftsTheResponseByWholeTicks) {
  auto c0 = base_config();
  c0.plant.unbalance.clear();
  auto c2 = c0;
  c2.chain.delay_s = 200e-6;  // exactly 2 samples
  SimBackend b0(c0), b2(c2);
  const auto y0 = run(b0, 60, false, 0.1);
  const auto y2 = run(b2, 62, false, 0.1);
  double scale = 0;
  for (int k = 0; k < 60; ++k) {
    scale = std::max(scale, std::abs(y0[static_cast<size_t>(k)].displacement_m[0]));
    EXPECT_NEAR(y2[static_cast<size_t>(k + 2)].displacement_m[0], y0[static_cast<size_t>(k)].displacement_m[0],
                1e-12 * scale + 1e-300)
        << k;
  }
  EXPECT_GT(scale, 0.0);
}

TEST(SimBackend, SkippedTicksIntegrateWithTheHeldCurrent) {
  const auto c = base_config();
  SimBackend every(c), skip(c);
  loop::CurrentFrame u;
  u.current_A = {0.05, -0.02, 0.01, 0.03};
  loop::SensorFrame a, b;
  every.write_currents(0.0, u);
  skip.write_currents(0.0, u);
  for (int k = 1; k <= 7; ++k) every.read_sensors(k * 1e-4, a);
  EXPECT_EQ(skip.read_sensors(7e-4, b), loop::StepStatus::kOk);
  EXPECT_EQ(a.displacement_m, b.displacement_m);
  EXPECT_EQ(skip.tick(), 7);
  EXPECT_EQ(skip.read_sensors(6e-4, b), loop::StepStatus::kIoError);  // time went backwards
}

TEST(SimBackend, SeededNoiseAndAdcAreReproducible) {
  auto c = base_config();
  c.chain.noise_rms_m = 0.2e-6;
  c.chain.noise_seed = 9;
  c.chain.adc_bits = 16;
  c.chain.adc_range_m = 0.5e-3;
  SimBackend a(c), b(c);
  const auto ya = run(a, 300, true), yb = run(b, 300, true);
  const double q = a.adc().step();
  for (size_t k = 0; k < ya.size(); ++k) {
    EXPECT_EQ(ya[k].displacement_m, yb[k].displacement_m);
    for (double v : ya[k].displacement_m) EXPECT_EQ(v, a.adc().code(v) * q);  // on the ADC grid
  }
}

TEST(SimBackend, DacLimitClipsAndReportsSaturation) {
  auto c = base_config();
  c.chain.dac_limit_A = 1.0;
  SimBackend b(c);
  loop::CurrentFrame u;
  u.current_A = {2.0, 0, 0, 0};
  EXPECT_EQ(b.write_currents(0.0, u), loop::StepStatus::kSaturated);
  loop::SensorFrame f;
  b.read_sensors(1e-4, f);
  EXPECT_EQ(f.current_A[0], 1.0);  // ideal amplifier: the coil carries the clipped command
}

TEST(SimBackend, NonlinearEngineIsSelectableAndAgreesForSmallMotions) {
  auto cl = base_config();
  cl.plant.max_speed_rpm = 0;
  auto cn = cl;
  cn.engine = SimBackendConfig::Engine::kNonlinear;
  cl.plant.unbalance.clear();
  cn.plant.unbalance.clear();
  auto cs = cl;  // with the static correction the nonlinear engine lacks
  cl.static_correction = false;
  SimBackend bl(cl), bn(cn), bs(cs);
  const auto yl = run(bl, 400, true, 0.2), yn = run(bn, 400, true, 0.2), ys = run(bs, 400, true, 0.2);
  double err = 0, err_s = 0, amp = 0;
  for (size_t k = 0; k < yl.size(); ++k)
    for (size_t c = 0; c < 4; ++c) {
      err = std::max(err, std::abs(yl[k].displacement_m[c] - yn[k].displacement_m[c]));
      err_s = std::max(err_s, std::abs(ys[k].displacement_m[c] - yn[k].displacement_m[c]));
      amp = std::max(amp, std::abs(yl[k].displacement_m[c]));
    }
  std::printf("SimBackend 0.2 A pulse: nonlinear vs linear %.2e, vs linear+static correction %.2e (of %.2e)\n", err,
              err_s, amp);
  EXPECT_GT(amp, 0.0);
  EXPECT_LT(err, 0.01 * amp);
  EXPECT_LT(err_s, 0.03 * amp);  // the truncated modes' quasi-static share of a pulse response
}

// The FRF-validation rig of the brief: kx +12 %, ki -7 %, 150 us delay, plus
// amplifier and sensor lags, noise, ADC, DAC limit, a run-up with unbalance.
TEST(SimBackend, ReadWriteDoNotAllocateOver1e5Ticks) {
  ASSERT_TRUE(test::counting_allocator_installed());
  auto c = base_config();
  c.plant.max_speed_rpm = 10500;
  c.chain.kx_scale = 1.12;
  c.chain.ki_scale = 0.93;
  c.chain.delay_s = 150e-6;
  c.chain.amplifier_bandwidth_hz = 2000;
  c.chain.sensor_bandwidth_hz = 10000;
  c.chain.noise_rms_m = 0.1e-6;
  c.chain.adc_bits = 16;
  c.chain.dac_limit_A = 2.0;
  c.speed.points = {{0.0, 0.0}, {10.0, 300.0}};
  SimBackend b(c);
  Pd pd;
  loop::SensorFrame f;
  std::uint64_t allocations = 0;
  bool ok = true;
  {
    test::AllocationCounter counter;
    for (int k = 0; k < 100000; ++k) {
      const double t = k * 1e-4;
      ok = ok && !control::is_error(b.read_sensors(t, f));
      ok = ok && !control::is_error(b.write_currents(t, pd.step(f)));
    }
    allocations = counter.allocations();
  }
  EXPECT_TRUE(ok);
  EXPECT_EQ(allocations, 0u);
  EXPECT_NEAR(f.speed_rad_s, 300.0 * 9.9999 / 10.0, 1e-9);  // last read at t = 9.9999 s on the ramp
  EXPECT_LT(std::abs(f.displacement_m[0]), 0.25e-3);  // still levitated at 10 s
  std::printf("SimBackend: %d plant states, speed %.1f rad/s at t = 10 s, |x_A| = %.2e m\n", b.n_states(),
              f.speed_rad_s, std::abs(f.displacement_m[0]));
}

}  // namespace
}  // namespace amb::io
