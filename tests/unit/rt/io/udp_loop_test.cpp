// The real ControlLoop over UdpBackend against UdpRigPeer on another thread
// (loopback), the peer simulating the point-mass rig the loop's tests use.
//
// Timeouts are generous (seconds) where only good packets are expected, and
// 50 ms where a case needs a timeout to happen, so the cases do not depend on
// how fast or loaded the machine is. Nothing asserts on durations.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <cmath>
#include <memory>
#include <vector>

#include "rt/io/point_mass_rig.hpp"
#include "rt/io/udp_backend.hpp"
#include "rt/io/udp_peer.hpp"
#include "rt/loop/loop.hpp"
#include "tests/support/counting_allocator.hpp"
#include "tests/unit/rt/loop/levitation_pid.hpp"

namespace amb::io {
namespace {

using loop::FaultCause;
using loop::LifecycleState;
using loop::LoopConfig;
using loop::LoopStats;
using loop::ControlLoop;
using loop::TelemetryFrame;
using loop::VirtualClock;

constexpr std::int64_t kPeriodNs = 100'000;
constexpr std::int64_t kGenerousTimeoutNs = 2'000'000'000;

std::unique_ptr<control::Controller> safe_pid() {
  return std::make_unique<control::Controller>(
      control::make_pid_controller(100, loop::testing::levitation_pid_config()));
}

std::vector<TelemetryFrame> drain(ControlLoop& loop) {
  std::vector<TelemetryFrame> frames(20000);
  frames.resize(loop.telemetry().pop_bulk(frames.data(), frames.size()));
  return frames;
}

/// Loop + backend + peer thread over one PointMassRig.
struct UdpRig {
  PointMassRig plant;
  UdpRigPeer peer{UdpRigPeerConfig{}, plant};
  std::unique_ptr<UdpBackend> backend;
  ControlLoop loop;

  explicit UdpRig(std::int64_t timeout_ns = kGenerousTimeoutNs, LoopConfig cfg = LoopConfig{}) {
    UdpBackendConfig bc;
    bc.peer_port = peer.local_port();
    bc.period_ns = kPeriodNs;
    bc.receive_timeout_ns = timeout_ns;
    backend = std::make_unique<UdpBackend>(bc);
    loop.configure(cfg, *backend, safe_pid());
    loop::LoopCommand cmd;
    cmd.levitate = true;
    loop.command(cmd);
    peer.start();
  }
  ~UdpRig() { peer.stop(); }

  /// Stops the peer once it has handled every current frame sent (the loop
  /// returns right after its last send, maybe before the peer read it), so
  /// peer-side counters are final. Bounded: gives up after 5 s.
  void stop_peer() {
    const std::int64_t give_up = loop::monotonic_now_ns() + 5'000'000'000;
    while (peer.counters().currents < backend->counters().currents_sent && loop::monotonic_now_ns() < give_up)
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    peer.stop();
  }

  std::vector<TelemetryFrame> run(std::int64_t n_ticks) {
    VirtualClock clock;
    LoopStats stats;
    loop::run_loop(clock, loop, kPeriodNs, n_ticks, stats);
    return drain(loop);
  }
};

void expect_clean(const UdpCounters& c) {
  EXPECT_EQ(c.lost, 0u);
  EXPECT_EQ(c.reordered, 0u);
  EXPECT_EQ(c.out_of_step, 0u);
  EXPECT_EQ(c.bad_crc, 0u);
  EXPECT_EQ(c.malformed, 0u);
  EXPECT_EQ(c.timeouts, 0u);
  EXPECT_EQ(c.send_errors, 0u);
  EXPECT_EQ(c.receive_errors, 0u);
  EXPECT_EQ(c.read_errors, 0u);
}

/// Index of the first telemetry frame with a latched fault, -1 if none.
long first_fault(const std::vector<TelemetryFrame>& f) {
  for (std::size_t i = 0; i < f.size(); ++i)
    if (f[i].lifecycle == LifecycleState::kFault) return static_cast<long>(i);
  return -1;
}

TEST(UdpLoop, LevitatesOverUdpBitForBitLikeTheInProcessPlant) {
  constexpr std::int64_t kTicks = 2000;
  UdpRig rig;
  const std::vector<TelemetryFrame> udp = rig.run(kTicks);
  rig.stop_peer();

  // Reference: the same loop driving the same plant directly.
  PointMassRig direct_plant;
  ControlLoop direct;
  direct.configure(LoopConfig{}, direct_plant, safe_pid());
  loop::LoopCommand cmd;
  cmd.levitate = true;
  direct.command(cmd);
  VirtualClock clock;
  LoopStats stats;
  loop::run_loop(clock, direct, kPeriodNs, kTicks, stats);
  const std::vector<TelemetryFrame> ref = drain(direct);

  ASSERT_EQ(udp.size(), static_cast<std::size_t>(kTicks));
  ASSERT_EQ(ref.size(), udp.size());
  const double clearance = LoopConfig{}.touchdown_clearance_m;
  for (std::size_t i = 0; i < udp.size(); ++i) {
    ASSERT_EQ(udp[i].lifecycle, LifecycleState::kLevitated) << "tick " << i;
    ASSERT_EQ(udp[i].displacement_m, ref[i].displacement_m) << "tick " << i;  // exact: doubles travel as bits
    ASSERT_EQ(udp[i].current_A, ref[i].current_A) << "tick " << i;
    for (double x : udp[i].displacement_m) ASSERT_LT(std::abs(x), 0.5 * clearance) << "tick " << i;
  }
  // Lifted off and settled: the sag under gravity (82 um before the integral
  // acts, closed-loop poles near -45 1/s) has decayed after 0.2 s.
  for (int axis = 0; axis < 4; ++axis) EXPECT_LT(std::abs(rig.plant.x(axis)), 5e-6) << axis;
  EXPECT_NEAR(rig.plant.current(1), 0.5 * 9.81 / 10.0, 0.05);
  // The peer answered the last current frame with a sample at t = N T; so
  // does the reference plant when asked for it.
  loop::SensorFrame last;
  ASSERT_EQ(direct_plant.read_sensors(static_cast<double>(kTicks * kPeriodNs) / 1e9, last), loop::StepStatus::kOk);
  for (int axis = 0; axis < 4; ++axis) EXPECT_EQ(rig.plant.x(axis), direct_plant.x(axis)) << axis;
  EXPECT_EQ(rig.plant.time_s(), direct_plant.time_s());

  EXPECT_EQ(rig.loop.status().lifecycle, LifecycleState::kLevitated);
  EXPECT_EQ(rig.loop.status().fault_cause, FaultCause::kNone);
  const UdpCounters c = rig.backend->counters();
  expect_clean(c);
  EXPECT_EQ(c.packets_ok, static_cast<std::uint64_t>(kTicks));
  EXPECT_EQ(c.currents_sent, static_cast<std::uint64_t>(kTicks));
  EXPECT_EQ(c.hellos_sent, 1u);
  EXPECT_EQ(rig.peer.counters().currents, static_cast<std::uint64_t>(kTicks));
  EXPECT_EQ(rig.peer.counters().bad_packets, 0u);
}

TEST(UdpLoop, DroppedPacketTimesOutCountsLostAndTripsAFault) {
  UdpRig rig(50'000'000);
  rig.peer.drop_sensor_frame(500);
  const std::vector<TelemetryFrame> f = rig.run(1000);
  rig.stop_peer();

  ASSERT_EQ(f.size(), 1000u);
  EXPECT_EQ(first_fault(f), 500);
  EXPECT_TRUE(f[500].status_flags & loop::kFlagIoError);
  EXPECT_TRUE(f[500].status_flags & loop::kFlagTripped);
  EXPECT_EQ(rig.loop.status().lifecycle, LifecycleState::kFault);
  EXPECT_EQ(rig.loop.status().fault_cause, FaultCause::kSensorFault);
  const UdpCounters c = rig.backend->counters();
  EXPECT_EQ(c.timeouts, 1u);
  EXPECT_EQ(c.lost, 1u);
  EXPECT_EQ(c.packets_ok, 999u);
  EXPECT_EQ(c.reordered, 0u);
  EXPECT_EQ(rig.peer.counters().dropped, 1u);
  // After the trip the loop goes on exchanging (zero currents, speed zero).
  EXPECT_EQ(c.currents_sent, 1000u);
  EXPECT_EQ(f.back().speed_command_rad_s, 0.0);
}

TEST(UdpLoop, ReorderedPacketIsDetected) {
  UdpRig rig(50'000'000);
  rig.peer.swap_sensor_frames(300);
  const std::vector<TelemetryFrame> f = rig.run(600);
  rig.stop_peer();

  // Frame 300 is held back, so tick 300 times out (the trip); frame 301 is
  // accepted at tick 301 and frame 300, arriving after it, is caught at 302.
  EXPECT_EQ(first_fault(f), 300);
  EXPECT_EQ(rig.loop.status().fault_cause, FaultCause::kSensorFault);
  const UdpCounters c = rig.backend->counters();
  EXPECT_EQ(c.reordered, 1u);
  EXPECT_EQ(c.timeouts, 1u);
  EXPECT_EQ(c.read_errors, 2u);  // tick 300 (timeout) and tick 302 (old frame)
  EXPECT_TRUE(f[302].status_flags & loop::kFlagIoError);
  EXPECT_FALSE(f[301].status_flags & loop::kFlagIoError);
  EXPECT_EQ(rig.peer.counters().swapped, 1u);
}

TEST(UdpLoop, DeadPeerTimesOutEveryTickAndTripsWithoutCrashing) {
  // 50 ms: long enough that a loaded machine never times out a live peer.
  UdpRig rig(50'000'000);
  rig.peer.go_silent_from(300);
  const std::vector<TelemetryFrame> f = rig.run(320);
  rig.stop_peer();

  ASSERT_EQ(f.size(), 320u);
  EXPECT_EQ(first_fault(f), 300);
  for (std::size_t i = 300; i < f.size(); ++i) EXPECT_TRUE(f[i].status_flags & loop::kFlagIoError) << i;
  EXPECT_EQ(rig.loop.status().fault_cause, FaultCause::kSensorFault);
  const UdpCounters c = rig.backend->counters();
  EXPECT_EQ(c.timeouts, 20u);
  EXPECT_EQ(c.packets_ok, 300u);
  EXPECT_EQ(c.read_errors, 20u);
  EXPECT_EQ(c.lost, 0u);  // nothing newer arrived: the frames are missing, not yet known lost
  // Every request was answered from the plant and then withheld, including
  // (if the peer saw it before stop()) the one for the frame after the run.
  const UdpRigPeerCounters p = rig.peer.counters();
  EXPECT_EQ(p.sensors_sent, 300u);
  EXPECT_EQ(p.dropped, p.hellos + p.currents - 300u);
  EXPECT_GE(p.dropped, 20u);
}

TEST(UdpLoop, CorruptedChecksumIsRejectedAndTrips) {
  UdpRig rig(50'000'000);
  rig.peer.corrupt_crc_of(700);
  const std::vector<TelemetryFrame> f = rig.run(800);
  rig.stop_peer();

  EXPECT_EQ(first_fault(f), 700);
  const UdpCounters c = rig.backend->counters();
  EXPECT_EQ(c.bad_crc, 1u);
  EXPECT_EQ(c.timeouts, 1u);  // the only copy of frame 700 was corrupt
  EXPECT_EQ(c.lost, 1u);
  EXPECT_EQ(c.packets_ok, 799u);
  EXPECT_EQ(rig.peer.counters().corrupted, 1u);
  // The corrupt frame's data never reached the controller: tick 700 shows
  // the sensor data of tick 699 (the loop keeps the last frame on an error).
  EXPECT_EQ(f[700].displacement_m, f[699].displacement_m);
}

// Skipped ticks (as after an overrun) through the loop: hello resync, the
// superseded frame discarded, and the physics still that of the plant driven
// directly with the same tick sequence.
TEST(UdpLoop, SkippedTicksResynchroniseWithoutAFault) {
  UdpRig rig;
  PointMassRig direct_plant;
  ControlLoop direct;
  direct.configure(LoopConfig{}, direct_plant, safe_pid());
  loop::LoopCommand cmd;
  cmd.levitate = true;
  direct.command(cmd);

  std::vector<std::int64_t> ticks;
  for (std::int64_t k = 0; k < 1500; ++k)
    if (!(k >= 400 && k < 402) && !(k >= 900 && k < 903)) ticks.push_back(k);
  for (const std::int64_t k : ticks) {
    const bool after_skip = k == 402 || k == 903;
    const loop::TickTiming timing{k, k * kPeriodNs, after_skip ? 1u : 0u, after_skip};
    rig.loop.tick(timing);
    direct.tick(timing);
  }
  rig.stop_peer();
  const std::vector<TelemetryFrame> udp = drain(rig.loop), ref = drain(direct);
  ASSERT_EQ(udp.size(), ticks.size());
  for (std::size_t i = 0; i < udp.size(); ++i) {
    ASSERT_EQ(udp[i].lifecycle, LifecycleState::kLevitated) << i;
    for (std::size_t a = 0; a < 4; ++a)  // the rig integrates a skip in two exact steps, the direct run in one
      ASSERT_NEAR(udp[i].displacement_m[a], ref[i].displacement_m[a], 1e-15) << i;
  }
  const UdpCounters c = rig.backend->counters();
  expect_clean(c);
  EXPECT_EQ(c.hellos_sent, 3u);
  EXPECT_EQ(c.stale, 2u);
  EXPECT_EQ(c.packets_ok, ticks.size());
}

/// Counts what the loop thread allocates inside the backend calls only.
struct AllocationCountingBackend final : loop::IoBackend {
  explicit AllocationCountingBackend(loop::IoBackend& b) : inner(b) {}
  loop::StepStatus read_sensors(double t, loop::SensorFrame& out) noexcept override {
    test::AllocationCounter n;
    const loop::StepStatus s = inner.read_sensors(t, out);
    allocations += n.allocations() + n.deallocations();
    ++calls;
    return s;
  }
  loop::StepStatus write_currents(double t, const loop::CurrentFrame& in) noexcept override {
    test::AllocationCounter n;
    const loop::StepStatus s = inner.write_currents(t, in);
    allocations += n.allocations() + n.deallocations();
    ++calls;
    return s;
  }
  loop::IoBackend& inner;
  std::uint64_t allocations = 0, calls = 0;
};

TEST(UdpLoop, BackendCallsNeverAllocate) {
  ASSERT_TRUE(test::counting_allocator_installed());
  constexpr std::int64_t kTicks = 10'000;
  PointMassRig plant;
  UdpRigPeer peer(UdpRigPeerConfig{}, plant);
  UdpBackendConfig bc;
  bc.peer_port = peer.local_port();
  bc.receive_timeout_ns = kGenerousTimeoutNs;
  UdpBackend backend(bc);
  AllocationCountingBackend counting(backend);
  ControlLoop loop;
  LoopConfig cfg;
  loop.configure(cfg, counting, safe_pid());
  loop::LoopCommand cmd;
  cmd.levitate = true;
  loop.command(cmd);
  peer.start();
  VirtualClock clock;
  LoopStats stats;
  std::vector<TelemetryFrame> buf(1024);
  for (std::int64_t done = 0; done < kTicks; done += 1000) {  // keep the telemetry ring from filling
    loop::run_loop(clock, loop, kPeriodNs, 1000, stats, nullptr, done);
    while (loop.telemetry().pop_bulk(buf.data(), buf.size()) > 0) {
    }
  }
  peer.stop();
  EXPECT_EQ(counting.calls, 2u * kTicks);
  EXPECT_EQ(counting.allocations, 0u);
  const UdpCounters c = backend.counters();
  expect_clean(c);
  EXPECT_EQ(c.packets_ok, static_cast<std::uint64_t>(kTicks));
  EXPECT_EQ(loop.status().lifecycle, LifecycleState::kLevitated);
}

// Under the real-time clock the machine decides how many ticks overrun, so
// this case asserts only what must hold whatever the timing: every overrun is
// followed by exactly one resync, and every tick got its frame or an error.
TEST(UdpLoop, RealTimeClockBookkeepingIsConsistent) {
  LoopConfig cfg;
  cfg.watchdog_overruns = 1'000'000;  // a loaded CI machine must not trip the watchdog here
  UdpRig rig(kGenerousTimeoutNs, cfg);
  LoopStats stats;
  loop::RtPolicyRequest policy;
  policy.fifo = false;
  policy.lock_memory = false;
  const loop::RealtimeRun r = loop::run_realtime(rig.loop, kPeriodNs, 2000, policy, stats);
  rig.stop_peer();
  const UdpCounters c = rig.backend->counters();
  const auto executed = static_cast<std::uint64_t>(r.summary.ticks_executed);
  // An overrun of the last executed tick is counted but followed by no read.
  const std::uint64_t resyncs = stats.overruns.load() - (stats.consecutive_overruns.load() > 0 ? 1u : 0u);
  EXPECT_EQ(c.hellos_sent, 1u + resyncs);
  EXPECT_EQ(c.stale, resyncs);
  EXPECT_EQ(c.packets_ok + c.timeouts, executed);
  EXPECT_EQ(c.currents_sent, executed);
  EXPECT_EQ(rig.peer.counters().currents, executed);
  EXPECT_EQ(c.bad_crc + c.malformed + c.reordered + c.out_of_step, 0u);
}

// The loop's tests and the peer tool now run the one shipped PointMassRig;
// two of them fed the same calls must agree bit for bit (what the UDP
// bit-for-bit comparisons above rely on).
TEST(PointMassRig, SameTrajectoryAsTheLoopFixture) {
  PointMassRig rig;
  PointMassRig fixture;
  loop::SensorFrame a, b;
  loop::CurrentFrame u;
  for (int k = 0; k < 500; ++k) {
    const double t = 1e-4 * k;
    ASSERT_EQ(rig.read_sensors(t, a), loop::StepStatus::kOk);
    ASSERT_EQ(fixture.read_sensors(t, b), loop::StepStatus::kOk);
    ASSERT_EQ(a.displacement_m, b.displacement_m) << k;
    for (std::size_t i = 0; i < a.monitored_m.size(); ++i) ASSERT_EQ(a.monitored_m[i], b.monitored_m[i]) << k;
    for (std::size_t i = 0; i < 4; ++i) u.current_A[i] = std::sin(0.01 * k + static_cast<double>(i));
    ASSERT_EQ(rig.write_currents(t, u), loop::StepStatus::kOk);
    ASSERT_EQ(fixture.write_currents(t, u), loop::StepStatus::kOk);
  }
  EXPECT_NE(a.displacement_m[1], 0.0);  // it did move
}

}  // namespace
}  // namespace amb::io
