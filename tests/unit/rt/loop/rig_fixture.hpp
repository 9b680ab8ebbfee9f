// A ControlLoop wired to the point-mass rig (rt/io/point_mass_rig.hpp), ticked by hand.
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "rt/loop/loop.hpp"
#include "rt/io/point_mass_rig.hpp"
#include "tests/unit/rt/loop/levitation_pid.hpp"

namespace amb::loop::testing {

inline constexpr std::int64_t kPeriodNs = 100'000;
inline constexpr std::uint32_t kSafeId = 100;

struct Rig {
  io::PointMassRig plant;
  ControlLoop loop;
  std::int64_t k = 0;  // next tick index
  LoopCommand cmd;

  explicit Rig(const LoopConfig& cfg = LoopConfig{}) {
    loop.configure(cfg, plant, std::make_unique<control::Controller>(
                                   control::make_pid_controller(kSafeId, levitation_pid_config())));
  }

  void send(const LoopCommand& c) {
    cmd = c;
    loop.command(cmd);
  }
  void levitate(double speed_rad_s = 0.0) {
    cmd.levitate = true;
    cmd.speed_command_rad_s = speed_rad_s;
    loop.command(cmd);
  }
  void clear_fault() {
    ++cmd.clear_fault_request;
    loop.command(cmd);
  }

  /// One tick; returns its telemetry frame (the ring is drained every tick).
  TelemetryFrame tick() {
    loop.tick(TickTiming{k, k * kPeriodNs, 0, false});
    ++k;
    TelemetryFrame f{}, last{};
    int n = 0;
    while (loop.telemetry().pop(f)) {
      last = f;
      ++n;
    }
    EXPECT_EQ(n, 1) << "one frame per tick";
    return last;
  }
  void ticks(int n) {
    for (int i = 0; i < n; ++i) tick();
  }
};

}  // namespace amb::loop::testing
