// The loop body -- commands, swaps, interlocks, controller, I/O, telemetry --
// must not allocate on the loop thread: 1e5 ticks each, counted by the
// replacement allocator. The daemon side runs on its own thread, where
// allocating is fine (the counters are per thread).
#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

#include "rt/loop/loop.hpp"
#include "tests/support/counting_allocator.hpp"
#include "tests/unit/rt/loop/levitation_pid.hpp"
#include "tests/unit/rt/loop/rig_fixture.hpp"

namespace amb::loop {
namespace {

using control::Controller;
using testing::kPeriodNs;
using testing::Rig;

constexpr std::int64_t kTicks = 100'000;

TEST(LoopNoAllocation, TicksWithTelemetryConsumerThread) {
  ASSERT_TRUE(test::counting_allocator_installed());
  Rig rig;
  rig.levitate(30.0);
  std::atomic<bool> done{false};
  std::uint64_t consumed = 0;
  std::thread consumer([&] {
    std::vector<TelemetryFrame> buf(512);
    while (!done.load(std::memory_order_acquire)) consumed += rig.loop.telemetry().pop_bulk(buf.data(), buf.size());
    consumed += rig.loop.telemetry().pop_bulk(buf.data(), buf.size());
    while (std::size_t n = rig.loop.telemetry().pop_bulk(buf.data(), buf.size())) consumed += n;
  });
  VirtualClock clock;
  LoopStats stats;
  std::uint64_t allocs = 0, frees = 0;
  {
    test::AllocationCounter counter;
    run_loop(clock, rig.loop, kPeriodNs, kTicks, stats);
    allocs = counter.allocations();
    frees = counter.deallocations();
  }
  done.store(true, std::memory_order_release);
  consumer.join();
  EXPECT_EQ(allocs, 0u);
  EXPECT_EQ(frees, 0u);
  EXPECT_EQ(consumed + rig.loop.telemetry().dropped(), static_cast<std::uint64_t>(kTicks));
  EXPECT_EQ(rig.loop.status().lifecycle, LifecycleState::kLevitated);
}

// No consumer: the ring (capacity 1024 here) fills and every further frame is
// dropped and counted -- exactly kTicks - 1024 -- without allocating.
TEST(LoopNoAllocation, FullTelemetryRingDropsAndCountsExactly) {
  LoopConfig cfg;
  cfg.telemetry_capacity = 1024;
  Rig rig(cfg);
  rig.levitate();
  VirtualClock clock;
  LoopStats stats;
  test::AllocationCounter counter;
  run_loop(clock, rig.loop, kPeriodNs, kTicks, stats);
  EXPECT_EQ(counter.allocations(), 0u);
  EXPECT_EQ(rig.loop.telemetry().dropped(), static_cast<std::uint64_t>(kTicks - 1024));
  EXPECT_EQ(rig.loop.status().telemetry_dropped, static_cast<std::uint64_t>(kTicks - 1024));
}

// Swap path under concurrency: a daemon thread keeps building controllers
// (allocating, on its own thread), offering them and collecting the retired
// ones while the loop thread ticks 1e5 times under the counter; in the middle
// an interlock trips (the trip path retires the active controller) and is
// cleared again.
TEST(LoopNoAllocation, ControllerSwapsAndTripUnderConcurrentDaemon) {
  Rig rig;
  rig.levitate();
  rig.ticks(2000);
  std::atomic<bool> done{false};
  std::uint64_t offered = 0, superseded = 0;
  std::thread daemon([&] {
    std::uint32_t id = 1;
    while (!done.load(std::memory_order_acquire)) {
      const double kp = 7000.0 + (id % 5) * 500.0;
      auto c = std::make_unique<Controller>(control::make_pid_controller(id, testing::levitation_pid_config(kp)));
      ++id;
      if (!rig.loop.offer_controller(std::move(c))) ++superseded;
      ++offered;
      rig.loop.collect_retired();
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  });
  std::uint64_t allocs = 0, frees = 0;
  {
    test::AllocationCounter counter;
    for (std::int64_t i = 0; i < kTicks; ++i) {
      if (i == kTicks / 2) rig.plant.current_sense_offset_A[3] = 4.0;  // trip ...
      if (i == kTicks / 2 + 1) rig.plant.current_sense_offset_A[3] = 0.0;
      if (i == kTicks / 2 + 100) {  // ... and clear (a command, as the daemon would)
        ++rig.cmd.clear_fault_request;
        rig.loop.command(rig.cmd);
      }
      rig.loop.tick(TickTiming{rig.k, rig.k * kPeriodNs, 0, false});
      ++rig.k;
    }
    allocs = counter.allocations();
    frees = counter.deallocations();
  }
  done.store(true, std::memory_order_release);
  daemon.join();
  rig.loop.collect_retired();
  EXPECT_EQ(allocs, 0u);
  EXPECT_EQ(frees, 0u);
  const LoopStatus st = rig.loop.status();
  EXPECT_GT(st.swaps, 10u);  // the swap path was really exercised
  EXPECT_EQ(st.trips, 1u);
  EXPECT_EQ(st.lifecycle, LifecycleState::kLevitated);
  // Every offered controller was taken, superseded, or is still waiting.
  const bool pending = st.swaps + superseded < offered;
  EXPECT_EQ(st.swaps + superseded + (pending ? 1u : 0u), offered);
}

}  // namespace
}  // namespace amb::loop
