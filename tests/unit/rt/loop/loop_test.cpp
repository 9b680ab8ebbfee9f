#include "rt/loop/loop.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <vector>

#include "rt/io/point_mass_rig.hpp"
#include "tests/unit/rt/loop/levitation_pid.hpp"
#include "tests/unit/rt/loop/rig_fixture.hpp"

namespace amb::loop {
namespace {

using control::Controller;
using testing::kPeriodNs;
using testing::kSafeId;
using testing::Rig;

// Gravity load per axis the integrator must end up carrying: k_i i = m g
// -> i = 0.5 kg * 9.81 m/s^2 / 10 N/A = 0.4905 A on the vertical axes.
constexpr double kGravityCurrentA = 0.5 * 9.81 / 10.0;

TEST(RigLoop, VirtualClockRunsNTicksWithExactTimeAndLevitates) {
  Rig rig;
  rig.levitate();
  VirtualClock clock;
  LoopStats stats;
  constexpr std::int64_t kN = 12345;
  const RunSummary r = run_loop(clock, rig.loop, kPeriodNs, kN, stats);

  EXPECT_EQ(r.ticks_executed, kN);
  EXPECT_EQ(r.ticks_scheduled, kN);
  EXPECT_EQ(r.end_ns - r.start_ns, kN * kPeriodNs);  // 1.2345 s in integer ns, exactly
  EXPECT_EQ(clock.now_ns(), (kN - 1) * kPeriodNs);    // slept to the last deadline, no drift
  EXPECT_EQ(rig.plant.last_read_t_s(), 1.2344);      // t of tick N-1, the nearest double to 1.2344
  EXPECT_EQ(rig.plant.reads(), kN);
  EXPECT_EQ(stats.ticks.load(), static_cast<std::uint64_t>(kN));
  EXPECT_EQ(stats.wake_latency_ns.count(), static_cast<std::uint64_t>(kN));
  EXPECT_EQ(stats.wake_latency_ns.max(), 0u);  // a virtual clock is never late
  EXPECT_EQ(stats.overruns.load(), 0u);

  // Telemetry: one frame per tick, in order, none dropped (ring of 16384).
  std::vector<TelemetryFrame> frames(static_cast<std::size_t>(kN) + 10);
  const std::size_t n = rig.loop.telemetry().pop_bulk(frames.data(), frames.size());
  ASSERT_EQ(n, static_cast<std::size_t>(kN));
  for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(frames[i].tick, i);
  EXPECT_EQ(frames[n - 1].t_s, 1.2344);
  EXPECT_EQ(rig.loop.telemetry().dropped(), 0u);

  // Physics: levitated at the set-point with the integrator carrying gravity.
  // The slowest closed-loop pole is near -45 1/s, so after 1.2 s the residual is
  // ~e^-55 of the initial sag; 1e-9 A / 1e-9 m leave room only for rounding.
  for (int axis : {1, 3}) {
    EXPECT_NEAR(rig.plant.current(axis), kGravityCurrentA, 1e-9) << axis;
    EXPECT_NEAR(rig.plant.x(axis), 0.0, 1e-9) << axis;
  }
  EXPECT_NEAR(rig.plant.current(0), 0.0, 1e-9);
  EXPECT_EQ(rig.loop.status().lifecycle, LifecycleState::kLevitated);
  EXPECT_EQ(rig.loop.status().fault_cause, FaultCause::kNone);
}

// A body that can pretend to be slow: on selected ticks it moves the virtual
// clock forward by a given amount, as a long computation would.
struct SlowBody {
  VirtualClock* clock;
  std::vector<std::pair<std::int64_t, std::int64_t>> extra;  // (tick, ns)
  std::vector<TickTiming> seen;
  void tick(const TickTiming& t) noexcept {
    seen.push_back(t);
    for (const auto& [tick, ns] : extra)
      if (tick == t.tick) clock->advance(ns);
  }
};

// Hand trace with P = 100 us:
//  tick 10 takes 2.5 P: ends at 12.5 P, deadline 11 P passed -> missed
//    ceil(1.5) = 2 periods (ticks 11, 12 skipped), tick 13 runs, flagged;
//  tick 20 takes exactly P: ends on the deadline 21 P -> not an overrun;
//  tick 30 takes P + 1 ns: 1 ns late -> 1 period (tick 31) skipped.
// 40 scheduled ticks: 37 executed, 3 missed, 2 overruns.
TEST(RunLoop, CountsMissedPeriodsAndSkipsAhead) {
  VirtualClock clock;
  SlowBody body{&clock, {{10, 25 * kPeriodNs / 10}, {20, kPeriodNs}, {30, kPeriodNs + 1}}, {}};
  body.seen.reserve(64);
  LoopStats stats;
  const RunSummary r = run_loop(clock, body, kPeriodNs, 40, stats);
  EXPECT_EQ(r.ticks_executed, 37);
  EXPECT_EQ(r.ticks_scheduled, 40);
  EXPECT_EQ(stats.missed_periods.load(), 3u);
  EXPECT_EQ(stats.overruns.load(), 2u);
  EXPECT_EQ(stats.max_consecutive_overruns.load(), 1u);
  std::set<std::int64_t> executed;
  for (const auto& t : body.seen) {
    executed.insert(t.tick);
    EXPECT_EQ(t.t_ns, t.tick * kPeriodNs);
  }
  for (std::int64_t skipped : {11, 12, 31}) EXPECT_EQ(executed.count(skipped), 0u) << skipped;
  for (const auto& t : body.seen) {
    if (t.tick == 13 || t.tick == 32) {
      EXPECT_TRUE(t.overran) << t.tick;
      EXPECT_EQ(t.consecutive_overruns, 1u);
    } else {
      EXPECT_FALSE(t.overran) << t.tick;
      EXPECT_EQ(t.consecutive_overruns, 0u);
    }
  }
}

struct RigWithSlowTicks {
  ControlLoop* loop;
  VirtualClock* clock;
  std::set<std::int64_t> slow;  // these ticks take 1.5 P
  void tick(const TickTiming& t) noexcept {
    loop->tick(t);
    if (slow.count(t.tick) != 0) clock->advance(kPeriodNs + kPeriodNs / 2);
  }
};

std::vector<TelemetryFrame> drain(ControlLoop& loop) {
  std::vector<TelemetryFrame> out(20000);
  out.resize(loop.telemetry().pop_bulk(out.data(), out.size()));
  return out;
}

// watchdog_overruns = 3. Each slow tick overruns by half a period and skips
// one tick, so slow ticks s, s+2, s+4 are three consecutive overruns and the
// next executed tick (s+6) must trip -- not before, and two in a row must not.
TEST(RigLoop, WatchdogTripsOnTheTickAfterNConsecutiveOverruns) {
  LoopConfig cfg;
  cfg.watchdog_overruns = 3;
  Rig rig(cfg);
  rig.levitate();
  VirtualClock clock;
  LoopStats stats;
  RigWithSlowTicks body{&rig.loop, &clock, {3100, 3102, 3200, 3202, 3204}};
  run_loop(clock, body, kPeriodNs, 3000, stats);
  drain(rig.loop);
  run_loop(clock, body, kPeriodNs, 400, stats, nullptr, 3000);
  const auto frames = drain(rig.loop);
  std::int64_t first_fault_tick = -1;
  for (const auto& f : frames) {
    if (f.lifecycle == LifecycleState::kFault && first_fault_tick < 0) {
      first_fault_tick = static_cast<std::int64_t>(f.tick);
      EXPECT_NE(f.status_flags & kFlagTripped, 0u);
      EXPECT_EQ(f.fault_cause, FaultCause::kWatchdog);
      EXPECT_EQ(f.speed_command_rad_s, 0.0);
    }
  }
  EXPECT_EQ(first_fault_tick, 3206);
  EXPECT_EQ(stats.max_consecutive_overruns.load(), 3u);
  EXPECT_EQ(rig.loop.status().trips, 1u);
}

std::unique_ptr<Controller> stiffer_pid(std::uint32_t id) {
  return std::make_unique<Controller>(control::make_pid_controller(id, testing::levitation_pid_config(9000.0, 18.0, 2e5)));
}

// A 40 N push on axis 0 exceeds what the PID can give (2.5 A * 10 N/A), so the
// rotor drifts out. The frame of the first tick whose measurement is beyond
// the 0.25 mm clearance must already be the trip: fault latched, speed
// command zero, the safe PID in charge. The fault stays latched after the
// push is gone and the rotor has recovered, until a clear request.
TEST(RigLoop, TouchdownTripsInTheSameTickAndLatchesUntilCleared) {
  Rig rig;
  rig.levitate(50.0);
  rig.ticks(3000);
  ASSERT_TRUE(rig.loop.offer_controller(stiffer_pid(7)));
  EXPECT_EQ(rig.tick().controller_id, 7u);
  rig.ticks(1000);
  EXPECT_EQ(rig.plant.speed_command(), 50.0);

  rig.plant.external_force_N[0] = 40.0;
  TelemetryFrame trip_frame{};
  bool seen_beyond = false;
  for (int i = 0; i < 5000 && !seen_beyond; ++i) {
    const TelemetryFrame f = rig.tick();
    if (std::abs(f.displacement_m[0]) > 0.25e-3) {
      seen_beyond = true;
      trip_frame = f;
    } else {
      ASSERT_EQ(f.lifecycle, LifecycleState::kLevitated) << "tripped before the condition, tick " << f.tick;
    }
  }
  ASSERT_TRUE(seen_beyond);
  RecordProperty("trip_tick", static_cast<int>(trip_frame.tick));
  rig.plant.external_force_N[0] = 0.0;
  EXPECT_NE(trip_frame.status_flags & kFlagTripped, 0u);
  EXPECT_EQ(trip_frame.lifecycle, LifecycleState::kFault);
  EXPECT_EQ(trip_frame.fault_cause, FaultCause::kTouchdown);
  EXPECT_EQ(trip_frame.controller_id, kSafeId);
  EXPECT_EQ(trip_frame.speed_command_rad_s, 0.0);
  EXPECT_EQ(rig.plant.speed_command(), 0.0);
  EXPECT_EQ(rig.loop.collect_retired(), 1u);  // controller 7 came back to be freed here

  rig.ticks(5000);  // the safe PID pulls the rotor back, the fault stays latched
  EXPECT_LT(std::abs(rig.plant.x(0)), 1e-6);
  EXPECT_EQ(rig.loop.status().lifecycle, LifecycleState::kFault);
  EXPECT_EQ(rig.loop.status().fault_cause, FaultCause::kTouchdown);
  EXPECT_EQ(rig.plant.speed_command(), 0.0);

  rig.clear_fault();
  const TelemetryFrame after = rig.tick();
  EXPECT_EQ(after.lifecycle, LifecycleState::kLevitated);
  EXPECT_EQ(after.fault_cause, FaultCause::kNone);
  EXPECT_EQ(after.status_flags & kFlagFault, 0u);
  EXPECT_EQ(after.speed_command_rad_s, 50.0);
}

TEST(RigLoop, OverCurrentTripsInTheSameTick) {
  Rig rig;
  rig.levitate();
  rig.ticks(2000);
  rig.plant.current_sense_offset_A[2] = 3.5;  // the amplifier reports 3.5 A more than asked: > 3 A
  const TelemetryFrame f = rig.tick();
  EXPECT_EQ(f.lifecycle, LifecycleState::kFault);
  EXPECT_EQ(f.fault_cause, FaultCause::kOverCurrent);
  EXPECT_NE(f.status_flags & kFlagTripped, 0u);
  rig.plant.current_sense_offset_A[2] = 0.0;
  rig.ticks(100);
  EXPECT_EQ(rig.loop.status().lifecycle, LifecycleState::kFault);  // latched
  EXPECT_NE(rig.loop.status().fault_bits & fault_bit(FaultCause::kOverCurrent), 0u);
}

TEST(RigLoop, NonFiniteSensorTripsAndDropsTheCurrents) {
  Rig rig;
  rig.levitate();
  rig.ticks(2000);
  rig.plant.sensor_offset_m[1] = std::numeric_limits<double>::quiet_NaN();
  const TelemetryFrame f = rig.tick();
  EXPECT_EQ(f.fault_cause, FaultCause::kSensorFault);
  for (double i : f.current_A) EXPECT_EQ(i, 0.0);
  EXPECT_EQ(f.status_flags & kFlagLevitating, 0u);
  rig.plant.sensor_offset_m[1] = 0.0;
  rig.plant.fail_reads = true;  // a second cause while latched: recorded, first cause kept
  rig.tick();
  EXPECT_EQ(rig.loop.status().fault_cause, FaultCause::kSensorFault);
  EXPECT_EQ(rig.loop.status().trips, 1u);
}

// The rotor rests on the lower touchdown bearing (y = -0.24 mm, inside the
// 0.25 mm clearance) and is jammed: lift-off at t = 0 never brings it below
// 0.5 * 0.25 mm, so the touchdown interlock never arms, and the first tick with
// t > 50 ms (tick 501, t = 50.1 ms) trips with kLiftoffTimeout.
TEST(RigLoop, LiftoffTimeoutWhenTheRotorDoesNotLift) {
  LoopConfig cfg;
  cfg.liftoff_timeout_s = 0.05;
  Rig rig(cfg);
  rig.plant.set_position(1, -0.24e-3);
  rig.plant.stuck = true;
  rig.levitate();
  for (int i = 0; i <= 500; ++i) {
    const TelemetryFrame f = rig.tick();
    ASSERT_EQ(f.lifecycle, LifecycleState::kLevitated) << i;
    ASSERT_EQ(f.status_flags & kFlagArmed, 0u);
  }
  const TelemetryFrame f = rig.tick();
  EXPECT_EQ(f.tick, 501u);
  EXPECT_EQ(f.fault_cause, FaultCause::kLiftoffTimeout);
}

// Same start from rest, rotor free: the PID lifts it, the interlock arms once
// |y| < 0.125 mm, and nothing trips.
TEST(RigLoop, LiftoffFromRestArmsTheTouchdownInterlock) {
  Rig rig;
  rig.plant.set_position(1, -0.24e-3);
  rig.levitate();
  TelemetryFrame f = rig.tick();
  EXPECT_EQ(f.status_flags & kFlagArmed, 0u);
  rig.ticks(3000);
  f = rig.tick();
  EXPECT_NE(f.status_flags & kFlagArmed, 0u);
  EXPECT_EQ(f.lifecycle, LifecycleState::kLevitated);
  EXPECT_LT(std::abs(rig.plant.x(1)), 1e-6);
}

TEST(RigLoop, LifecycleTransitions) {
  io::PointMassRig plant;
  ControlLoop loop;
  EXPECT_EQ(loop.status().lifecycle, LifecycleState::kUnconfigured);
  loop.tick(TickTiming{});  // does nothing before configure
  EXPECT_EQ(plant.reads(), 0);

  EXPECT_THROW(loop.configure(LoopConfig{}, plant, nullptr), ConfigError);
  auto ss_only = std::make_unique<Controller>(control::make_state_space_controller(
      1, DiscreteStateSpace{Mat::Zero(1, 1), Mat::Zero(1, 4), Mat::Zero(4, 1), Mat::Zero(4, 4), 1e-4, {}, {}},
      control::OutputLimits{}));
  EXPECT_THROW(loop.configure(LoopConfig{}, plant, std::move(ss_only)), ConfigError);  // safe one must be a PID
  auto wrong_ts = testing::levitation_pid_config();
  wrong_ts.ts_s = 2e-4;
  EXPECT_THROW(loop.configure(LoopConfig{}, plant,
                              std::make_unique<Controller>(control::make_pid_controller(1, wrong_ts))),
               ConfigError);

  Rig rig;
  EXPECT_EQ(rig.loop.status().lifecycle, LifecycleState::kConfigured);
  TelemetryFrame f = rig.tick();
  EXPECT_EQ(f.lifecycle, LifecycleState::kConfigured);
  for (double i : f.current_A) EXPECT_EQ(i, 0.0);  // not levitating: no control current
  rig.levitate();
  f = rig.tick();
  EXPECT_EQ(f.lifecycle, LifecycleState::kLevitated);
  EXPECT_NE(f.status_flags & kFlagLevitating, 0u);
  EXPECT_THROW(rig.loop.configure(LoopConfig{}, rig.plant, stiffer_pid(1)), ConfigError);
  LoopCommand land = rig.cmd;
  land.levitate = false;
  rig.send(land);
  f = rig.tick();
  EXPECT_EQ(f.lifecycle, LifecycleState::kConfigured);
  for (double i : f.current_A) EXPECT_EQ(i, 0.0);

  // Controllers that do not fit the loop are refused at the daemon side.
  auto too_strong = testing::levitation_pid_config(8000, 17, 2.4e5, /*limit_A=*/5.0);
  EXPECT_THROW(rig.loop.offer_controller(std::make_unique<Controller>(control::make_pid_controller(9, too_strong))),
               ConfigError);
}

}  // namespace
}  // namespace amb::loop
