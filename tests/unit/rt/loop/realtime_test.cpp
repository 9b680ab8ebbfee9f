// The real-time mode on this machine: 0.2 s at 10 kHz under MonotonicClock.
// No timing pass/fail here (timings belong in bench/); the test checks that
// the run completes its schedule, that every executed tick is accounted for in
// the statistics, and reports policy, overruns and latency as properties.
#include <gtest/gtest.h>

#include "rt/loop/loop.hpp"
#include "tests/unit/rt/loop/rig_fixture.hpp"

namespace amb::loop {
namespace {

TEST(RealtimeLoop, Runs200msAt10kHzAndReports) {
  testing::Rig rig;
  rig.levitate();
  LoopStats stats;
  RtPolicyRequest req;
  req.priority = 80;
  req.lock_memory = true;
  const RealtimeRun run = run_realtime(rig.loop, testing::kPeriodNs, 2000, req, stats);

  // Schedule: executed + skipped covers 2000 periods (more only if the very
  // last tick overran past the end).
  EXPECT_GE(run.summary.ticks_scheduled, 2000);
  EXPECT_EQ(run.summary.ticks_scheduled,
            run.summary.ticks_executed + static_cast<std::int64_t>(stats.missed_periods.load()));
  EXPECT_EQ(stats.ticks.load(), static_cast<std::uint64_t>(run.summary.ticks_executed));
  EXPECT_EQ(stats.wake_latency_ns.count(), stats.ticks.load());
  EXPECT_EQ(stats.compute_ns.count(), stats.ticks.load());
  EXPECT_GT(stats.compute_ns.max(), 0u);
  EXPECT_LE(stats.compute_ns.percentile(0.5), stats.compute_ns.max());
  EXPECT_EQ(rig.loop.status().ticks, stats.ticks.load());
  EXPECT_FALSE(run.policy.policy.empty());
  if (!run.policy.realtime()) {
    EXPECT_FALSE(run.policy.sched_error.empty());
  }

  RecordProperty("policy", run.policy.summary());
  RecordProperty("ticks_executed", static_cast<int>(run.summary.ticks_executed));
  RecordProperty("overruns", static_cast<int>(stats.overruns.load()));
  RecordProperty("missed_periods", static_cast<int>(stats.missed_periods.load()));
  RecordProperty("wake_p50_ns", static_cast<int>(stats.wake_latency_ns.percentile(0.5)));
  RecordProperty("wake_p99_ns", static_cast<int>(stats.wake_latency_ns.percentile(0.99)));
  RecordProperty("wake_max_ns", static_cast<int>(stats.wake_latency_ns.max()));
  RecordProperty("compute_p50_ns", static_cast<int>(stats.compute_ns.percentile(0.5)));
  RecordProperty("compute_max_ns", static_cast<int>(stats.compute_ns.max()));
  RecordProperty("lifecycle", to_string(rig.loop.status().lifecycle));
}

}  // namespace
}  // namespace amb::loop
