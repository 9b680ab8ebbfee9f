// One simulated rig driven as fast as possible: the campaigns' rig.
//
// A campaign runs on the same ControlLoop tick (controller, interlocks,
// excitation, telemetry) and the same SimBackend a live rig uses; only the
// clock is virtual (DESIGN.md section 1: one step function, many drivers).
// The session runs the loop in chunks no longer than half the telemetry
// ring and drains the ring between chunks on the same thread, so no frame is
// ever dropped and no consumer thread is needed: every campaign worker owns
// one session and sessions share nothing, which is what makes a campaign on
// several workers give the same numbers whatever the thread count.
//
// restart() puts the rig back into a known state (plant at rest in its
// equilibrium, tick 0, fresh controllers, noise from a given seed, levitated)
// so each campaign point is reproducible on its own.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <vector>

#include "numerics/campaign/rig_driver.hpp"
#include "rt/io/sim_backend.hpp"
#include "rt/loop/loop.hpp"

namespace amb::campaign {

using ControllerFactory = std::function<std::unique_ptr<control::Controller>()>;

/// Everything that defines a simulated rig and how it is controlled.
struct SimRig {
  io::SimBackendConfig backend;
  loop::LoopConfig loop;
  ControllerFactory safe_controller;  ///< the PID (the loop's fallback); required
  ControllerFactory controller;       ///< optional: offered on top (PID + LQG), taken at tick 0
};

class RigSession final : public RigDriver {
 public:
  /// Builds the backend (the speed table: the expensive part) and the loop,
  /// and levitates (the state restart() gives, with the configured seed).
  explicit RigSession(const SimRig& rig);

  /// Rig at rest in its equilibrium at tick 0, controllers fresh, noise from
  /// `noise_seed`, levitate commanded (speed command zero). Linear engine
  /// only (a nonlinear rig is built anew instead).
  void restart(std::uint64_t noise_seed) override;

  /// Newest-wins command, taken at the next tick.
  void command(const loop::LoopCommand& c) override { loop_->command(c); command_ = c; }
  [[nodiscard]] const loop::LoopCommand& last_command() const noexcept override { return command_; }

  /// Runs n ticks and hands every telemetry frame to `sink` in tick order.
  /// Throws RigFault when the loop latched a fault (after draining).
  void run(std::int64_t n_ticks, const std::function<void(const loop::TelemetryFrame&)>& sink) override;

  [[nodiscard]] std::int64_t tick() const noexcept override { return next_tick_; }
  [[nodiscard]] double ts_s() const noexcept override { return rig_.loop.period_s(); }
  std::span<double> excitation_table(int slot) override { return loop_->excitation_table(slot); }
  /// The drive follows the speed command at SimBackendConfig::speed's limit.
  [[nodiscard]] bool drive_ramps() const noexcept override { return true; }
  [[nodiscard]] double amplifier_limit_A() const noexcept override { return rig_.loop.amplifier_limit_A; }
  [[nodiscard]] io::SimBackend& backend() noexcept { return *backend_; }
  [[nodiscard]] loop::ControlLoop& loop() noexcept { return *loop_; }
  [[nodiscard]] const loop::LoopStats& stats() const noexcept { return stats_; }

 private:
  void start_loop();
  SimRig rig_;
  std::unique_ptr<io::SimBackend> backend_;
  std::unique_ptr<loop::ControlLoop> loop_;  // anew per restart: a levitated loop cannot be reconfigured
  loop::VirtualClock clock_;
  loop::LoopStats stats_;
  loop::LoopCommand command_{};
  std::int64_t next_tick_ = 0;
  std::vector<loop::TelemetryFrame> buffer_;
};

}  // namespace amb::campaign
