// The simulated rig's touchdown bearings (SimBackendConfig::touchdown_gap_m):
// the linear model alone diverges without control (negative magnet
// stiffness, pole ~ +w_r) until the numbers overflow, which left the live
// simulated rig in NaN after any touchdown (issue 12). With the bearings the
// rotor is caught at the gap and held at rest while no current is commanded,
// and the same PD lifts it off again.
#include <gtest/gtest.h>

#include <cmath>

#include "rt/io/sim_backend.hpp"
#include "numerics/model/presets.hpp"
#include "tests/support/counting_allocator.hpp"

namespace amb::io {
namespace {

SimBackendConfig config(double gap_m) {
  SimBackendConfig c;
  c.rotor = model::paper_rig();
  c.plant.max_speed_rpm = 3000;
  c.plant.speed_resolution_rpm = 25;
  const auto fem = model::assemble(c.rotor);
  c.plant.unbalance = {{fem.disk_nodes[0], 1e-5, 0.0}};
  c.speed.source = plant::SpeedProfileConfig::Source::kCommand;
  c.speed.max_accel_rad_s2 = 1e6;
  c.touchdown_gap_m = gap_m;
  c.chain.noise_rms_m = 0.5e-6;  // as the live rig: a controller's output is never exactly zero
  return c;
}

// A PD on every axis (stiffness 1e5 N/m beyond kx), as the sim backend test's.
struct Pd {
  double kp, kd, a, ts = 1e-4;
  std::array<double, 4> y_prev{}, v{};
  Pd() {
    const auto fem = model::assemble(model::paper_rig());
    kp = (1e5 + fem.amb_kx_n_m[0]) / fem.amb_ki_n_a[0];
    kd = 100.0 / fem.amb_ki_n_a[0];
    a = std::exp(-2 * kPi * 1500.0 * ts);
  }
  loop::CurrentFrame step(const loop::SensorFrame& f, double speed) {
    loop::CurrentFrame c;
    for (size_t k = 0; k < 4; ++k) {
      v[k] = a * v[k] + (1 - a) * (f.displacement_m[k] - y_prev[k]) / ts;
      y_prev[k] = f.displacement_m[k];
      c.current_A[k] = -(kp * f.displacement_m[k] + kd * v[k]);
    }
    c.speed_command_rad_s = speed;
    return c;
  }
};

struct Trace {
  double max_abs = 0;
  bool finite = true;
};

// `ticks` from tick k0, with the PD (control) or zero current, at 2000 rpm.
Trace run(SimBackend& b, std::int64_t& k, int ticks, bool control, Pd pd = Pd()) {
  Trace r;
  loop::SensorFrame f;
  for (int i = 0; i < ticks; ++i, ++k) {
    const double t = static_cast<double>(k) * 1e-4;
    EXPECT_FALSE(control::is_error(b.read_sensors(t, f)));
    for (double x : f.displacement_m) {
      r.finite = r.finite && std::isfinite(x);
      r.max_abs = std::max(r.max_abs, std::abs(x));
    }
    loop::CurrentFrame c = control ? pd.step(f, rpm_to_rad_s(2000)) : loop::CurrentFrame{};
    c.speed_command_rad_s = rpm_to_rad_s(2000);  // the drive keeps turning either way
    b.write_currents(t, c);
  }
  return r;
}

TEST(SimTouchdown, WithoutBearingsTheUncontrolledRotorDiverges) {
  SimBackend b(config(0.0));
  std::int64_t k = 0;
  run(b, k, 5000, true);
  const Trace open = run(b, k, 20000, false);
  EXPECT_TRUE(!open.finite || open.max_abs > 1e-2) << open.max_abs;  // metres: far beyond any clearance
}

TEST(SimTouchdown, BearingsCatchTheRotorAndItLiftsOffAgain) {
  SimBackend b(config(0.3e-3));
  std::int64_t k = 0;
  const Trace lev = run(b, k, 5000, true);
  EXPECT_LT(lev.max_abs, 0.1e-3);
  EXPECT_EQ(b.landings(), 0u);
  const Trace open = run(b, k, 20000, false);  // 2 s with no current, shaft at 2000 rpm
  EXPECT_TRUE(open.finite);
  EXPECT_LE(open.max_abs, 0.3e-3 + 1e-6);  // the last reading before the catch may reach the gap
  EXPECT_GE(b.landings(), 1u);
  EXPECT_TRUE(b.landed());
  const auto landings = b.landings();
  const Trace again = run(b, k, 10000, true);  // the PD lifts it off and holds it
  EXPECT_TRUE(again.finite);
  EXPECT_FALSE(b.landed());
  EXPECT_EQ(b.landings(), landings);
  loop::SensorFrame f;
  b.read_sensors(static_cast<double>(k) * 1e-4, f);
  for (double x : f.displacement_m) EXPECT_LT(std::abs(x), 0.1e-3);
}

TEST(SimTouchdown, CatchingAllocatesNothing) {
  SimBackend b(config(0.3e-3));
  std::int64_t k = 0;
  run(b, k, 2000, true);
  const Pd pd;  // assembles the FEM model (allocates): before the counter
  ASSERT_TRUE(test::counting_allocator_installed());
  test::AllocationCounter count;
  run(b, k, 20000, false, pd);  // diverges, is caught, rests
  EXPECT_EQ(count.allocations(), 0u);
  EXPECT_GE(b.landings(), 1u);
}

}  // namespace
}  // namespace amb::io
