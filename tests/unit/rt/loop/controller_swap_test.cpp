// Controller swaps through the mailbox, at tick boundaries, bumpless.
#include <gtest/gtest.h>

#include <cmath>

#include "rt/loop/loop.hpp"
#include "tests/unit/rt/loop/levitation_pid.hpp"
#include "tests/unit/rt/loop/rig_fixture.hpp"

namespace amb::loop {
namespace {

using control::Controller;
using testing::kSafeId;
using testing::Rig;

// New controller: different PID gains plus a 6-state state-space part with a
// direct feed-through (so its first output, with x = 0, is D y, not zero).
control::PidConfig new_pid() { return testing::levitation_pid_config(9500.0, 15.0, 1.5e5); }

DiscreteStateSpace new_ss() {
  DiscreteStateSpace ss;
  ss.A = 0.6 * Mat::Identity(6, 6);
  ss.A(0, 1) = 0.1;
  ss.B = Mat::Zero(6, 4);
  ss.C = Mat::Zero(4, 6);
  for (int i = 0; i < 4; ++i) {
    ss.B(i, i) = 1.0;
    ss.C(i, i) = -200.0;
  }
  ss.D = -300.0 * Mat::Identity(4, 4);
  ss.D(0, 1) = 50.0;
  ss.ts_s = 1e-4;
  return ss;
}

control::OutputLimits limits(double l) {
  control::OutputLimits o;
  o.u_min_A.setConstant(-l);
  o.u_max_A.setConstant(l);
  return o;
}

// Levitate on the safe PID until the integrators carry gravity, offer the
// parallel controller 7 between ticks k0-1 and k0, and check:
//  - frame k0-1 was computed by the safe PID (id 100), frame k0 by 7, and only
//    frame k0 carries the swap flag: the swap happened at that boundary;
//  - the command of tick k0 equals the new controller's own output from the
//    carried PID state, evaluated here from the formulas of pid.hpp with the
//    new gains and the old controller's state (I, v, y_prev) as it was at the
//    end of tick k0-1, plus D y for the state-space part (x = 0);
//  - that command differs from a fresh (integrator-reset) start by the carried
//    integral, i.e. the carry-over is what prevents a ~0.49 A drop.
TEST(ControllerSwap, HappensAtTickBoundaryAndIsBumpless) {
  Rig rig;
  rig.levitate();
  rig.ticks(5000);
  const std::int64_t k0 = rig.k;
  const control::PidState old_state = rig.loop.active_controller().state.parts.pid;  // loop idle: safe to read
  ASSERT_EQ(rig.loop.active_controller().id(), kSafeId);
  ASSERT_GT(old_state.axis[1].integral_A, 0.45);  // gravity load being carried

  ASSERT_TRUE(rig.loop.offer_controller(
      std::make_unique<Controller>(control::make_parallel_controller(7, new_pid(), new_ss(), limits(2.5)))));
  const TelemetryFrame f = rig.tick();
  EXPECT_EQ(f.tick, static_cast<std::uint64_t>(k0));
  EXPECT_EQ(f.controller_id, 7u);
  EXPECT_NE(f.status_flags & kFlagSwapped, 0u);

  Eigen::Vector4d y;
  for (int i = 0; i < 4; ++i) y[i] = f.displacement_m[static_cast<std::size_t>(i)];
  const DiscreteStateSpace ss = new_ss();
  const Eigen::Vector4d u_ss = ss.D * y;  // C x with x = 0 contributes nothing
  const double T = 1e-4, tau = 1.0 / (2.0 * kPi * 2000.0);
  const double a = tau / (tau + T), b = 1.0 / (tau + T);
  const control::PidConfig g = new_pid();
  for (int i = 0; i < 4; ++i) {
    const auto& s = old_state.axis[static_cast<std::size_t>(i)];
    const auto& gi = g.axis[static_cast<std::size_t>(i)];
    const double e = -y[i];
    const double v = a * s.rate_m_s + b * (y[i] - s.y_prev_m);
    const double expected = gi.kp_A_per_m * e + (s.integral_A + gi.ki_A_per_m_s * T * e) - gi.kd_A_s_per_m * v + u_ss[i];
    ASSERT_LT(std::abs(expected), 2.5) << "expected value must not be clipped for this comparison";
    // Currents are O(1) A; 1e-12 A is many orders above the rounding of the
    // dozen operations involved and far below any physical effect.
    EXPECT_NEAR(f.current_A[static_cast<std::size_t>(i)], expected, 1e-12) << "axis " << i;
    if (i == 1 || i == 3) {
      EXPECT_GT(std::abs(f.current_A[static_cast<std::size_t>(i)] - (expected - s.integral_A)), 0.45);
    }
  }

  // Steady again on the new controller, no fault, one swap counted.
  rig.ticks(5000);
  EXPECT_EQ(rig.loop.status().lifecycle, LifecycleState::kLevitated);
  EXPECT_EQ(rig.loop.status().swaps, 1u);
  EXPECT_LT(std::abs(rig.plant.x(1)), 1e-6);
  // The safe PID is never retired (the loop keeps it for trips).
  EXPECT_EQ(rig.loop.collect_retired(), 0u);
}

TEST(ControllerSwap, ReplacedControllersComeBackAndSupersededOffersAreDropped) {
  Rig rig;
  rig.levitate();
  rig.ticks(2000);
  auto pid = [](std::uint32_t id) {
    return std::make_unique<Controller>(control::make_pid_controller(id, testing::levitation_pid_config()));
  };
  ASSERT_TRUE(rig.loop.offer_controller(pid(1)));
  EXPECT_EQ(rig.tick().controller_id, 1u);
  ASSERT_TRUE(rig.loop.offer_controller(pid(2)));
  EXPECT_FALSE(rig.loop.offer_controller(pid(3)));  // 2 never reached the loop: deleted by offer()
  TelemetryFrame f = rig.tick();
  EXPECT_EQ(f.controller_id, 3u);
  f = rig.tick();
  EXPECT_EQ(f.status_flags & kFlagSwapped, 0u);  // nothing new: no second swap
  EXPECT_EQ(rig.loop.collect_retired(), 1u);     // controller 1
  EXPECT_EQ(rig.loop.status().swaps, 2u);
}

TEST(ControllerSwap, NoSwapWhileFaultLatched) {
  Rig rig;
  rig.levitate();
  rig.ticks(2000);
  rig.plant.current_sense_offset_A[0] = 5.0;
  ASSERT_EQ(rig.tick().fault_cause, FaultCause::kOverCurrent);
  rig.plant.current_sense_offset_A[0] = 0.0;
  rig.loop.offer_controller(
      std::make_unique<Controller>(control::make_pid_controller(42, testing::levitation_pid_config())));
  for (int i = 0; i < 20; ++i) ASSERT_EQ(rig.tick().controller_id, kSafeId);
  rig.clear_fault();
  const TelemetryFrame f = rig.tick();  // clear first, then the swap, in the same tick
  EXPECT_EQ(f.lifecycle, LifecycleState::kLevitated);
  EXPECT_EQ(f.controller_id, 42u);
}

}  // namespace
}  // namespace amb::loop
