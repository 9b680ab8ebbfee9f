// Several independent experiments on one simulated rig, run together: the
// batched counterpart of RigSession.
//
// Each lane is a full ControlLoop (the same tick the real-time thread runs:
// controller, interlocks, excitation, telemetry) on its own lane of an
// io::SimBatch, whose modal plant steps every lane with one batched step. So
// the campaign code that drives lane b sees what it would see on a RigSession
// of its own, to rounding (tests/unit/numerics/campaign/batch_session_test.cpp),
// and a tick of B experiments costs one plant step instead of B dense ones.
//
// All lanes run in lockstep on the same tick count: what differs between them
// is their commands (excitation), their noise seeds and so their results. The
// ticks are driven directly (no run_loop): under a virtual clock run_loop adds
// only the wake/compute histograms, which a campaign does not read.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "numerics/campaign/rig_session.hpp"
#include "rt/io/sim_batch.hpp"

namespace amb::campaign {

class BatchSession {
 public:
  /// Whether the rig can run batched (io::SimBatch::supports); `why` says why not.
  static bool supports(const SimRig& rig, std::string* why = nullptr);

  /// Builds the batch (speed table, modal form) and `lanes` loops, and
  /// restarts them with the configured noise seed in every lane.
  BatchSession(const SimRig& rig, int lanes, plant::KernelIsa isa = plant::KernelIsa::kAuto);

  /// RigSession::restart for every lane, lane b's noise from seeds[b].
  void restart(std::span<const std::uint64_t> seeds);
  void command(int lane, const loop::LoopCommand& c);
  [[nodiscard]] const loop::LoopCommand& last_command(int lane) const { return commands_[static_cast<size_t>(lane)]; }

  /// Runs n ticks of every lane; sink(lane, frame) gets each lane's frames in
  /// tick order (lane by lane per chunk of 1,024 ticks). Throws RigFault when
  /// a lane's loop latched a fault or the batch lost lockstep (after draining).
  void run(std::int64_t n_ticks, const std::function<void(int, const loop::TelemetryFrame&)>& sink);

  [[nodiscard]] int lanes() const noexcept { return batch_->lanes(); }
  [[nodiscard]] std::int64_t tick() const noexcept { return next_tick_; }
  [[nodiscard]] double ts_s() const noexcept { return rig_.loop.period_s(); }
  [[nodiscard]] double amplifier_limit_A() const noexcept { return rig_.loop.amplifier_limit_A; }
  [[nodiscard]] io::SimBatch& batch() noexcept { return *batch_; }
  [[nodiscard]] loop::ControlLoop& loop(int lane) noexcept { return *loops_[static_cast<size_t>(lane)]; }

 private:
  void start_loops();
  SimRig rig_;
  std::unique_ptr<io::SimBatch> batch_;
  std::vector<std::unique_ptr<loop::ControlLoop>> loops_;
  std::vector<loop::LoopCommand> commands_;
  std::int64_t next_tick_ = 0;
  std::vector<loop::TelemetryFrame> buffer_;
};

}  // namespace amb::campaign
