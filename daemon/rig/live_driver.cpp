#include "daemon/rig/live_driver.hpp"

#include <string>
#include <thread>

namespace amb::daemon {

namespace {
constexpr std::size_t kTapFrames = std::size_t{1} << 17;
// The consumer thread drains the loop's ring every ~2 ms: a command sent now
// is taken by the loop at most a few ticks after the newest frame seen here,
// and excitations are scheduled this far ahead of it.
constexpr std::int64_t kLeadTicks = 100;
constexpr auto kTelemetryTimeout = std::chrono::seconds(2);
}  // namespace

LiveRigDriver::LiveRigDriver(LiveRig& rig)
    : rig_(rig), tap_(std::make_shared<bridge::SpscRing<loop::TelemetryFrame>>(kTapFrames)), buf_(4096) {
  last_ = rig_.command();
  last_.excitation = loop::Excitation{};
  rig_.set_tap(tap_);
  // Learn where the loop is: excitations are scheduled from its tick index.
  const auto deadline = std::chrono::steady_clock::now() + kTelemetryTimeout;
  while (last_seen_ < 0) {
    drain(nullptr, -1);
    if (last_seen_ >= 0) break;
    if (std::chrono::steady_clock::now() > deadline) {
      rig_.set_tap(nullptr);
      throw campaign::RigFault("no telemetry from the live rig");
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

LiveRigDriver::~LiveRigDriver() {
  // Never leave an excitation playing after the campaign (done or aborted).
  rig_.campaign_command(rig_.command().speed_command_rad_s, loop::Excitation{});
  rig_.set_tap(nullptr);
}

void LiveRigDriver::check_rig() const {
  const auto st = rig_.status();
  if (st.lifecycle == loop::LifecycleState::kFault)
    throw campaign::RigFault(std::string("the live rig faulted (") + loop::to_string(st.fault_cause) + ")");
  if (st.lifecycle != loop::LifecycleState::kLevitated)
    throw campaign::RigFault("the live rig is not levitated (levitate it before a live campaign)");
  if (tap_->dropped() > 0) throw campaign::RigFault("the campaign fell more than 13 s behind the live rig's telemetry");
}

void LiveRigDriver::restart(std::uint64_t) { check_rig(); }

void LiveRigDriver::command(const loop::LoopCommand& c) {
  last_ = c;
  rig_.campaign_command(c.speed_command_rad_s, c.excitation);
}

std::int64_t LiveRigDriver::tick() const { return std::max(last_seen_, delivered_) + kLeadTicks; }

void LiveRigDriver::drain(const std::function<void(const loop::TelemetryFrame&)>* sink, std::int64_t until_tick) {
  for (;;) {
    // Never pop past until_tick: ticks grow by at least one per frame, so
    // until_tick - last_seen_ frames cannot overshoot, and the frames after
    // it stay in the tap for the next run() (a run-up's tracking needs all).
    std::size_t want = buf_.size();
    if (sink != nullptr) {
      const std::int64_t room = until_tick - last_seen_;
      if (room <= 0) return;
      want = std::min<std::size_t>(want, static_cast<std::size_t>(room));
    }
    const std::size_t n = tap_->pop_bulk(buf_.data(), want);
    if (n == 0) return;
    for (std::size_t i = 0; i < n; ++i) {
      const auto k = static_cast<std::int64_t>(buf_[i].tick);
      last_seen_ = std::max(last_seen_, k);
      if (sink != nullptr && k > delivered_ && k <= until_tick) {
        (*sink)(buf_[i]);
        delivered_ = k;
      }
    }
  }
}

void LiveRigDriver::run(std::int64_t n_ticks, const std::function<void(const loop::TelemetryFrame&)>& sink) {
  const std::int64_t until = tick() + n_ticks - 1;
  auto last_progress = std::chrono::steady_clock::now();
  std::int64_t seen = last_seen_;
  while (last_seen_ < until) {
    check_rig();
    drain(&sink, until);
    if (last_seen_ != seen) {
      seen = last_seen_;
      last_progress = std::chrono::steady_clock::now();
    } else if (std::chrono::steady_clock::now() - last_progress > kTelemetryTimeout) {
      throw campaign::RigFault("no telemetry from the live rig for 2 s");
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }
  delivered_ = std::max(delivered_, until);
}

std::span<double> LiveRigDriver::excitation_table(int slot) {
  // The loop may still be playing this slot for a tick after the last command.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(1);
  while (rig_.excitation_slot_in_use() == slot) {
    if (std::chrono::steady_clock::now() > deadline) throw campaign::RigFault("excitation table still in use");
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return rig_.excitation_table(slot);
}

}  // namespace amb::daemon
