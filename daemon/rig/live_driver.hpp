// A campaign on the live rig: the RigDriver (numerics/campaign/rig_driver.hpp) over
// the daemon's real-time loop, on the simulated rig or on hardware over UDP.
//
// The campaign thread commands the loop through LiveRig (speed set-point and
// excitation; levitation stays the operator's) and reads every telemetry
// frame through a tap the consumer thread fills next to the WebSocket
// stream: a 2^17-frame SPSC ring (13 s at 10 kHz), so a campaign that analyses
// slower than real time for a while loses nothing; if it fell behind further
// the ring would drop, and the driver reports that as a fault rather than
// analysing a record with holes. Frames come in tick order; ticks skipped by
// overruns are simply absent (the analyses index samples by tick).
//
// The loop cannot be reset, so restart() only checks that it is levitated
// and not faulted; the excitation is switched off when the driver goes.
#pragma once

#include <chrono>
#include <memory>

#include "daemon/rig/live_rig.hpp"
#include "numerics/campaign/rig_driver.hpp"

namespace amb::daemon {

class LiveRigDriver final : public campaign::RigDriver {
 public:
  explicit LiveRigDriver(LiveRig& rig);
  ~LiveRigDriver() override;
  LiveRigDriver(const LiveRigDriver&) = delete;
  LiveRigDriver& operator=(const LiveRigDriver&) = delete;

  void restart(std::uint64_t noise_seed) override;
  void command(const loop::LoopCommand& c) override;
  [[nodiscard]] const loop::LoopCommand& last_command() const override { return last_; }
  void run(std::int64_t n_ticks, const std::function<void(const loop::TelemetryFrame&)>& sink) override;
  [[nodiscard]] std::int64_t tick() const override;
  [[nodiscard]] double ts_s() const override { return rig_.period_s(); }
  std::span<double> excitation_table(int slot) override;
  [[nodiscard]] bool drive_ramps() const override { return false; }
  [[nodiscard]] double amplifier_limit_A() const override { return rig_.amplifier_limit_A(); }

 private:
  /// Pops what the tap holds (with a sink: up to until_tick) and hands the
  /// frames not yet delivered to `sink`; without a sink only skips ahead.
  void drain(const std::function<void(const loop::TelemetryFrame&)>* sink, std::int64_t until_tick);
  void check_rig() const;

  LiveRig& rig_;
  std::shared_ptr<bridge::SpscRing<loop::TelemetryFrame>> tap_;
  loop::LoopCommand last_{};
  std::int64_t last_seen_ = -1;   // newest frame tick popped
  std::int64_t delivered_ = -1;   // newest frame tick handed to a sink
  std::vector<loop::TelemetryFrame> buf_;
};

}  // namespace amb::daemon
