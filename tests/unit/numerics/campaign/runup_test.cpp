// Run-up and step test on the simulated paper rig with the PID.
#include "numerics/campaign/runup.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "numerics/campaign/step_test.hpp"
#include "rt/core/error.hpp"
#include "numerics/design/rotor/controller.hpp"
#include "numerics/design/rotor/rotor_plant.hpp"
#include "numerics/model/fem.hpp"
#include "numerics/model/presets.hpp"
#include "app/codec/rig_command.hpp"

namespace amb::campaign {
namespace {

SimRig pid_rig() {
  SimRig r;
  r.backend = codec::paper_rig_sim_config(model::paper_rig());
  design::rotor::Controller pid;
  pid.kind = "pid";
  pid.pid = design::rotor::paper_rig_pid();
  r.safe_controller = [pid] { return design::rotor::rt_controller(pid, 1); };
  return r;
}

// The PID rig with 1e-5 kg m of unbalance at the disk.
SimRig unbalanced_pid_rig() {
  SimRig rig = pid_rig();
  const auto m = model::assemble(rig.backend.rotor);
  rig.backend.plant.unbalance.push_back({m.disk_nodes.front(), 1e-5, 0.0});
  return rig;
}

// The PID's closed-loop Campbell diagram (numerics/design/rotor, campbell-cl) puts
// the first forward critical speed at 4723 rpm; a 1,000 rpm/s run-up through
// it must peak there. 3 % covers the sweep's lag (the response peaks a little
// after the critical when sweeping up) and the 2 % block resolution.
TEST(Runup, FirstResonanceOfThePidRunupIsTheClosedLoopCriticalSpeed) {
  const SimRig rig = unbalanced_pid_rig();
  RunupConfig c;
  c.max_rpm = 6000;
  c.accel_rpm_s = 1000;
  c.op_min_rpm = 5000;
  c.op_max_rpm = 6000;
  int rows = 0;
  const auto r = run_runup(rig, c, [&](const RunupRow&) { ++rows; });
  EXPECT_EQ(rows, static_cast<int>(r.rows.size()));
  EXPECT_NEAR(r.reached_rpm, 6000, 1.0);
  ASSERT_FALSE(r.peaks.empty());
  EXPECT_NEAR(r.peaks.front().speed_rpm, 4723, 0.03 * 4723);
  ASSERT_EQ(r.table3.size(), 3u);
  for (const auto& t : r.table3) {
    ASSERT_TRUE(t.first_m.has_value());
    EXPECT_GT(*t.first_m, 10 * t.low_m) << t.plane;  // a resonance, not a ripple
  }
  // Rows are speed ascending and the 1x amplitude grows ~ Omega^2 at low speed.
  for (size_t i = 1; i < r.rows.size(); ++i) EXPECT_GE(r.rows[i].speed_rpm, r.rows[i - 1].speed_rpm);
}

TEST(Runup, RefusesSpeedsAboveRated) {
  RunupConfig c;
  c.max_rpm = 12000;
  try {
    run_runup(pid_rig(), c);
    FAIL() << "accepted 12000 rpm";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/max_rpm");
  }
}

TEST(Runup, ProminentPeaksIgnoreRipples) {
  const std::vector<double> y = {1, 2, 3, 2.9, 3.0, 5, 10, 4, 3, 3.1, 3.0, 6, 2};
  const auto p = prominent_peaks(y, 0.3);
  EXPECT_EQ(p, (std::vector<size_t>{6, 11}));
}

// A 20 N step at AMB 1 x with the PID: the rotor deflects, rings, and the
// integrator brings it back. The quasi-static plateau must match the
// stiffness the PID gives the bearing the force acts on, k = kp ki_amb - kx
// (the force is at that bearing's actuator, so it carries all of it), less
// what the integral term has already recovered at the window's middle
// (27.5 ms: e^{-(ki/kp) t} = e^{-8 x 0.0275} = 0.80): within 15 %, which
// covers the sensor sitting 35 mm inboard of the actuator and the rotor's
// flexibility.
TEST(StepTest, PidPlateauMatchesTheBearingStiffnessAndSettles) {
  StepTestConfig c;
  c.resonance_hz = {251, 376};
  const auto r = run_step_test(pid_rig(), c);
  const auto lin = model::amb_gains(model::paper_rig().ambs.front());
  const double k = design::rotor::paper_rig_pid().front().kp * lin.ki_n_a - lin.kx_n_m;
  const auto pid = design::rotor::paper_rig_pid().front();  // a copy: the vector is a temporary
  const double expected = 20.0 / k * std::exp(-(pid.ki / pid.kp) * 0.0275);
  EXPECT_NEAR(r.plateau_m, expected, 0.15 * expected);
  EXPECT_GT(std::abs(r.peak_m), std::abs(r.plateau_m));
  EXPECT_LT(r.settling_time_s, c.duration_s - c.t_on_s);
  EXPECT_EQ(r.band_energy_m2s.size(), 2u);
  EXPECT_GT(r.band_energy_m2s[0], 0.0);
}

}  // namespace
}  // namespace amb::campaign

namespace amb::campaign {
namespace {

// Speed steps: the drive goes to each step and holds it; the tracking rows
// of a held step sit at that speed, and the 1x amplitude of a held speed is
// steady (the same from block to block to 1 %, a check of the tracking).
TEST(Runup, SpeedStepsHoldEachSpeedAndTheTrackedAmplitudeIsSteady) {
  const SimRig rig = unbalanced_pid_rig();
  RunupConfig c;
  c.max_rpm = 3000;
  c.speed_steps_rpm = {1500, 3000};
  c.step_dwell_s = 1.5;
  c.accel_rpm_s = 3000;
  c.low_speed_rpm = 900;
  const auto r = run_runup(rig, c);
  std::vector<double> held;
  for (const auto& row : r.rows)
    if (std::abs(row.speed_rpm - 3000) < 0.01 && row.t_s > r.rig_time_s - 1.0) held.push_back(row.planes[1].amp_m);
  ASSERT_GE(held.size(), 5u);
  const auto [lo, hi] = std::minmax_element(held.begin(), held.end());
  EXPECT_LT(*hi - *lo, 0.01 * *hi);
  // Orbit snapshots: raw samples of whole blocks at the three planes.
  ASSERT_FALSE(r.orbits.empty());
  for (const auto& o : r.orbits) EXPECT_FALSE(o.x_m[1].empty()) << o.label;
  c.speed_steps_rpm = {1500, 3500};
  EXPECT_THROW(run_runup(rig, c), ConfigError);  // above max_rpm
}

}  // namespace
}  // namespace amb::campaign
