// Watches the live rig for a fault while a run owns it (a live campaign, a
// record run): a telemetry subscriber of the stream hub, 100 Hz, called on
// the rig's consumer thread. The first sample in fault latches the speed at
// that moment and raises the run's abort flag so the run stops at its next
// poll; the run manager then records the run as failed with the cause
// ("rig fault: touchdown at 3012 rpm") rather than as aborted or completed.
//
// Only a transition into fault is the run's: a rig already in fault when
// the watch starts must first be seen healthy.
#pragma once

#include <atomic>
#include <cmath>
#include <memory>
#include <utility>

#include "daemon/stream/hub.hpp"
#include "rt/core/types.hpp"

namespace amb::daemon {

class FaultWatch final : public StreamSink {
 public:
  /// `stop_run` is shared with the run: the hub may still hold the watch for
  /// a moment after the run let it go.
  FaultWatch(bool rig_in_fault_now, std::shared_ptr<std::atomic<bool>> stop_run)
      : armed_(!rig_in_fault_now), stop_run_(std::move(stop_run)) {
    telemetry_hz = kRateHz;
  }

  void on_telemetry(const TelemetrySample& s) override {
    const bool fault = s.lifecycle == loop::LifecycleState::kFault;
    if (!fault) {
      armed_ = true;
      return;
    }
    if (!armed_ || tripped_.load(std::memory_order_relaxed)) return;
    speed_rpm_.store(rad_s_to_rpm(s.speed_rad_s), std::memory_order_relaxed);
    tripped_.store(true, std::memory_order_release);
    stop_run_->store(true);
  }
  void on_event(const std::shared_ptr<const nlohmann::json>&) override {}

  /// Did the rig fault while watched?
  [[nodiscard]] bool tripped() const noexcept { return tripped_.load(std::memory_order_acquire); }
  /// The rotor speed in the first sample in fault (valid once tripped).
  [[nodiscard]] double speed_rpm() const noexcept { return speed_rpm_.load(std::memory_order_relaxed); }
  /// Was the rig healthy at some point while watched (or at the start)?
  [[nodiscard]] bool armed() const noexcept { return armed_.load(); }

  static constexpr double kRateHz = 100.0;

 private:
  std::atomic<bool> armed_;
  std::shared_ptr<std::atomic<bool>> stop_run_;
  std::atomic<bool> tripped_{false};
  std::atomic<double> speed_rpm_{0.0};
};

}  // namespace amb::daemon
