// Test excitation in the loop: added to one axis after the controller, only
// while levitated, phase from the tick index, tables played periodically, and
// no allocation on the loop thread.
#include <gtest/gtest.h>

#include <cmath>

#include "rt/loop/loop.hpp"
#include "tests/support/counting_allocator.hpp"
#include "tests/unit/rt/loop/rig_fixture.hpp"

namespace amb::loop {
namespace {

using testing::kPeriodNs;
using testing::Rig;

TEST(LoopExcitation, SineIsAddedOnItsChannelOnlyWhileLevitatedAndOnlyInItsWindow) {
  Rig rig;
  LoopCommand c;
  c.excitation.kind = Excitation::Kind::kSine;
  c.excitation.channel = 2;
  c.excitation.amplitude_A = 0.3;
  c.excitation.frequency_hz = 123.0;
  c.excitation.start_tick = 10;
  c.excitation.end_tick = 50;
  rig.send(c);  // not levitating: no excitation
  for (int k = 0; k < 20; ++k) EXPECT_EQ(rig.tick().excitation_A, 0.0);
  c.levitate = true;
  rig.send(c);
  for (std::int64_t k = 20; k < 60; ++k) {
    const auto f = rig.tick();
    const double expected = k < 50 ? 0.3 * std::sin(2 * kPi * 123.0 * static_cast<double>(k - 10) * 1e-4) : 0.0;
    EXPECT_NEAR(f.excitation_A, expected, 1e-12) << k;
  }
}

TEST(LoopExcitation, TablePlaysPeriodicallyFromItsSlotAndReportsTheSlotInUse) {
  LoopConfig cfg;
  cfg.excitation_table_capacity = 8;
  Rig rig(cfg);
  auto tab = rig.loop.excitation_table(1);
  ASSERT_EQ(tab.size(), 8u);
  for (size_t i = 0; i < 5; ++i) tab[i] = static_cast<double>(i) - 2.0;
  EXPECT_TRUE(rig.loop.excitation_table(2).empty());
  LoopCommand c;
  c.levitate = true;
  c.excitation.kind = Excitation::Kind::kTable;
  c.excitation.channel = 0;
  c.excitation.amplitude_A = 0.1;
  c.excitation.table_slot = 1;
  c.excitation.table_length = 5;
  c.excitation.start_tick = 3;
  rig.send(c);
  EXPECT_EQ(rig.loop.excitation_slot_in_use(), -1);
  for (std::int64_t k = 0; k < 20; ++k) {
    const auto f = rig.tick();
    const double expected = k >= 3 ? 0.1 * (static_cast<double>((k - 3) % 5) - 2.0) : 0.0;
    EXPECT_NEAR(f.excitation_A, expected, 1e-15) << k;
  }
  EXPECT_EQ(rig.loop.excitation_slot_in_use(), 1);
  c.excitation.table_length = 9;  // longer than the slot: ignored
  rig.send(c);
  EXPECT_EQ(rig.tick().excitation_A, 0.0);
  EXPECT_EQ(rig.loop.excitation_slot_in_use(), -1);
}

TEST(LoopExcitation, ExcitedTicksDoNotAllocate) {
  ASSERT_TRUE(test::counting_allocator_installed());
  LoopConfig cfg;
  cfg.excitation_table_capacity = 64;
  cfg.telemetry_capacity = 1024;
  Rig rig(cfg);
  LoopCommand c;
  c.levitate = true;
  c.excitation.kind = Excitation::Kind::kSine;
  c.excitation.amplitude_A = 0.05;
  c.excitation.frequency_hz = 77.0;
  rig.send(c);
  VirtualClock clock;
  LoopStats stats;
  test::AllocationCounter counter;
  run_loop(clock, rig.loop, kPeriodNs, 50'000, stats);
  c.excitation.kind = Excitation::Kind::kTable;
  c.excitation.table_length = 64;
  rig.loop.command(c);
  run_loop(clock, rig.loop, kPeriodNs, 50'000, stats, nullptr, 50'000);
  EXPECT_EQ(counter.allocations(), 0u);
}

}  // namespace
}  // namespace amb::loop
