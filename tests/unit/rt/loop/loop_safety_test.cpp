// The loop's supervision of a spinning rotor (issue 12): simulated pacing
// (rig time per computed tick), the watchdog on missed time, stop and
// emergency stop, and the trial window's fallback after a swap. Plant: the
// shipped point-mass rig (rt/io/point_mass_rig.hpp), four unstable 1-DOF
// masses (pole +200 1/s): what it does open loop and under a PID is known in
// closed form, so each expectation below is a physical statement.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "rt/control/controller.hpp"
#include "rt/io/point_mass_rig.hpp"
#include "rt/loop/clock.hpp"
#include "rt/loop/loop.hpp"
#include "tests/unit/rt/loop/levitation_pid.hpp"

namespace amb::loop {
namespace {

constexpr std::int64_t kP = 100'000;  // ns

/// The shared levitation PID (levitation_pid.hpp) with kp and the current limit chosen.
control::PidConfig pid_config(double kp, double limit_A = 2.5) {
  return testing::levitation_pid_config(kp, 17.0, 2.4e5, limit_A);
}

std::unique_ptr<control::Controller> pid(std::uint32_t id, double kp) {
  return std::make_unique<control::Controller>(control::make_pid_controller(id, pid_config(kp)));
}

struct Bench {
  io::PointMassRig plant;
  ControlLoop loop;
  VirtualClock clock;
  LoopStats stats;
  std::int64_t k = 0;
  LoopCommand cmd;
  std::vector<TelemetryFrame> frames;

  explicit Bench(LoopConfig cfg = {}) {
    cfg.telemetry_capacity = 1 << 16;
    loop.configure(cfg, plant, pid(1, 8000.0));
    frames.resize(1 << 16);
  }
  void send() { loop.command(cmd); }
  // Runs n ticks, returns the frames (drained).
  std::vector<TelemetryFrame> run(std::int64_t n) {
    const auto r = run_loop(clock, loop, kP, n, stats, nullptr, k);
    k += r.ticks_scheduled;
    frames.resize(1 << 16);
    frames.resize(loop.telemetry().pop_bulk(frames.data(), frames.size()));
    loop.collect_retired();
    return frames;
  }
  double max_abs_x(const std::vector<TelemetryFrame>& f) const {
    double m = 0;
    for (const auto& fr : f)
      for (double x : fr.displacement_m) m = std::max(m, std::abs(x));
    return m;
  }
};

// A body that takes `extra_ns` longer on each tick in `slow`.
struct LateBody {
  ControlLoop* loop;
  VirtualClock* clock;
  std::int64_t from, to, extra_ns;
  void tick(const TickTiming& t) noexcept {
    loop->tick(t);
    if (t.tick >= from && t.tick < to) clock->advance(extra_ns);
  }
};

// Simulated pacing: however late the host, every tick is executed, rig time
// is k T, and the lateness is booked as lag, not as missed periods.
TEST(RunLoopPacing, SimulatedPacingNeverSkipsAndReportsTheLag) {
  Bench b;
  b.cmd.levitate = true;
  b.send();
  LateBody body{&b.loop, &b.clock, 1000, 1500, 3 * kP};  // 500 ticks each 3 P late
  const auto r = run_loop(b.clock, body, kP, 3000, b.stats, nullptr, 0, Pacing::kSimulated);
  EXPECT_EQ(r.ticks_executed, 3000);
  EXPECT_EQ(r.ticks_scheduled, 3000);
  EXPECT_EQ(b.stats.missed_periods.load(), 0u);
  EXPECT_EQ(b.stats.overruns.load(), 0u);
  EXPECT_EQ(b.stats.late_ticks.load(), 500u);
  // Each slow tick ends 3 P after its deadline, i.e. 2 P after the next one.
  EXPECT_EQ(b.stats.lag_ns.load(), 500 * 2 * kP);
  EXPECT_EQ(b.loop.status().lifecycle, LifecycleState::kLevitated);
  // The same load under deadline pacing skips: of the indices 1000..1499
  // every third executes (167), each missing the 2 periods after it.
  Bench d;
  d.cmd.levitate = true;
  d.send();
  LateBody body2{&d.loop, &d.clock, 1000, 1500, 3 * kP};
  run_loop(d.clock, body2, kP, 3000, d.stats);
  EXPECT_EQ(d.stats.missed_periods.load(), 334u);
}

// Missed time, not consecutive overruns: one 2 ms gap (the current held for
// 20 periods) trips a 1 ms gap watchdog although it is a single overrun.
TEST(RigLoopWatchdog, OneLongGapTripsTheMissedTimeWatchdog) {
  LoopConfig cfg;
  cfg.watchdog_overruns = 1000;  // the consecutive rule cannot fire
  cfg.watchdog_max_gap_s = 1e-3;
  Bench b(cfg);
  b.cmd.levitate = true;
  b.send();
  b.run(3000);
  LateBody body{&b.loop, &b.clock, 3100, 3101, 19 * kP};  // tick 3100 ends 19 P late
  run_loop(b.clock, body, kP, 200, b.stats, nullptr, 3000);
  const auto st = b.loop.status();
  EXPECT_EQ(st.lifecycle, LifecycleState::kFault);
  EXPECT_EQ(st.fault_cause, FaultCause::kWatchdog);
  EXPECT_LE(b.stats.max_consecutive_overruns.load(), 1u);
}

TEST(RigLoopWatchdog, ManyShortGapsTripTheMissedFraction) {
  LoopConfig cfg;
  cfg.watchdog_overruns = 1000;
  cfg.watchdog_missed_fraction = 0.1;
  cfg.watchdog_window_s = 0.1;
  Bench b(cfg);
  b.cmd.levitate = true;
  b.send();
  b.run(3000);
  // Every 4th tick overruns by just over a period (exactly one would end on
  // the deadline, not an overrun): 1 missed in 4 = 25 % > 10 %.
  struct Every4 {
    ControlLoop* loop;
    VirtualClock* clock;
    void tick(const TickTiming& t) noexcept {
      loop->tick(t);
      if (t.tick % 4 == 0) clock->advance(kP + 1);
    }
  } body{&b.loop, &b.clock};
  run_loop(b.clock, body, kP, 3000, b.stats, nullptr, 3000);
  EXPECT_EQ(b.loop.status().fault_cause, FaultCause::kWatchdog);
  EXPECT_EQ(b.stats.max_consecutive_overruns.load(), 1u);
}

// Stop: the applied speed set-point ramps from the shaft speed at the
// configured rate; the rotor stays levitated until the shaft is at rest,
// then is set down, with no fault; it does not lift off again until asked.
TEST(RigLoopStop, RampsDownAndSetsTheRotorDownAtRest) {
  LoopConfig cfg;
  cfg.stop_decel_rad_s2 = 200.0;  // the point-mass rig's speed follows the command at once
  Bench b(cfg);
  b.cmd.levitate = true;
  b.cmd.speed_command_rad_s = 100.0;
  b.send();
  b.run(5000);
  b.cmd.stop = StopMode::kRamp;
  b.send();
  const auto f = b.run(8000);  // 0.8 s: 100 rad/s at 200 rad/s^2 takes 0.5 s
  ASSERT_FALSE(f.empty());
  // Ramp: frame j of the stop has the set-point 100 - 200 * (j + 1) T.
  for (std::size_t j = 0; j < 4000; j += 500)
    EXPECT_NEAR(f[j].speed_command_rad_s, std::max(0.0, 100.0 - 200.0 * 1e-4 * static_cast<double>(j + 1)), 1e-9) << j;
  std::size_t landed = 0;
  while (landed < f.size() && (f[landed].status_flags & kFlagLevitating)) ++landed;
  ASSERT_LT(landed, f.size()) << "never set down";
  EXPECT_GE(landed, 4900u);  // not before the ramp reached zero
  EXPECT_LE(landed, 5100u);
  for (const auto& fr : f) EXPECT_NE(fr.lifecycle, LifecycleState::kFault);
  EXPECT_EQ(b.loop.status().lifecycle, LifecycleState::kConfigured);
  EXPECT_EQ(b.loop.status().stop, StopMode::kRamp);
  // Levitate again: stop cleared, lift-off.
  b.cmd.stop = StopMode::kNone;
  b.cmd.speed_command_rad_s = 0.0;
  b.send();
  b.run(10);
  EXPECT_EQ(b.loop.status().lifecycle, LifecycleState::kLevitated);
}

TEST(RigLoopStop, EmergencyStopDropsAtOnceEvenWhenFaulted) {
  Bench b;
  b.cmd.levitate = true;
  b.cmd.speed_command_rad_s = 100.0;
  b.send();
  b.run(3000);
  b.cmd.stop = StopMode::kEmergency;
  b.send();
  const auto f = b.run(2);
  EXPECT_EQ(f[0].speed_command_rad_s, 0.0);
  EXPECT_EQ(f[0].status_flags & kFlagLevitating, 0u);
  for (double i : f[0].current_A) EXPECT_EQ(i, 0.0);
  EXPECT_EQ(b.loop.status().lifecycle, LifecycleState::kConfigured);
}

// The trial window: a controller that cannot hold the rotor (kp below the
// negative stiffness: ks / ki = 2,000 A/m) is swapped in; the orbit grows
// as e^{t sqrt((ks - ki kp)/m)} and the loop falls back to the previous PID
// before the touchdown clearance, in 10 of 10 tries at different phases.
TEST(RigLoopTrial, UnstableControllerFallsBackBeforeTouchdown) {
  for (int trial = 0; trial < 10; ++trial) {
    LoopConfig cfg;
    cfg.trial_window_s = 2.0;
    Bench b(cfg);
    b.cmd.levitate = true;
    b.send();
    b.run(3000 + 37 * trial);
    ASSERT_TRUE(b.loop.offer_controller(pid(7, 1500.0)));
    const auto f = b.run(10000);
    const auto st = b.loop.status();
    EXPECT_EQ(st.lifecycle, LifecycleState::kLevitated) << trial;
    EXPECT_EQ(st.trips, 0u) << trial;
    EXPECT_EQ(st.fallbacks, 1u) << trial;
    EXPECT_EQ(st.last_fallback_from_id, 7u);
    EXPECT_EQ(st.active_controller_id, 1u);
    EXPECT_LT(b.max_abs_x(f), cfg.touchdown_clearance_m) << trial;
    int marked = 0;
    for (const auto& fr : f) marked += (fr.status_flags & kFlagFallback) ? 1 : 0;
    EXPECT_EQ(marked, 1);
  }
}

// A good controller survives its window; the kept one is retired when the
// window ends, and the trial flag clears.
TEST(RigLoopTrial, StableControllerKeepsTheRig) {
  LoopConfig cfg;
  cfg.trial_window_s = 0.5;
  Bench b(cfg);
  b.cmd.levitate = true;
  b.send();
  b.run(3000);
  ASSERT_TRUE(b.loop.offer_controller(pid(9, 9000.0)));
  b.run(100);
  EXPECT_TRUE(b.loop.status().trial_active);
  EXPECT_EQ(b.loop.status().trial_previous_id, 1u);
  b.run(6000);
  const auto st = b.loop.status();
  EXPECT_FALSE(st.trial_active);
  EXPECT_EQ(st.fallbacks, 0u);
  EXPECT_EQ(st.active_controller_id, 9u);
}

// Saturation for longer than trial_saturation_s is a fallback cause too.
TEST(RigLoopTrial, SaturatedOutputFallsBack) {
  LoopConfig cfg;
  cfg.trial_window_s = 2.0;
  cfg.trial_orbit_fraction = 1.0;
  cfg.trial_growth_factor = 1e6;  // only saturation can fire
  cfg.trial_saturation_s = 0.01;
  cfg.touchdown_clearance_m = 5e-3;  // and no touchdown within the 10 ms
  Bench b(cfg);
  b.cmd.levitate = true;
  b.send();
  b.run(3000);
  // +-0.45 A cannot carry the weight (m g / ki = 0.49 A): saturated at once on
  // the vertical axes; the rotor sinks (x = (cosh(w t) - 1) a / w^2, 55 um
  // after 10 ms) and the loop falls back at 10 ms.
  ASSERT_TRUE(b.loop.offer_controller(
      std::make_unique<control::Controller>(control::make_pid_controller(5, pid_config(8000.0, 0.45)))));
  b.run(2000);
  EXPECT_EQ(b.loop.status().trips, 0u);
  EXPECT_EQ(b.loop.status().fallbacks, 1u);
  EXPECT_EQ(b.loop.status().last_fallback_cause, FallbackCause::kSaturation);
}

}  // namespace
}  // namespace amb::loop
