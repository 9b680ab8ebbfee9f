// The live rig: the 10 kHz loop the daemon supervises, always running.
//
// Wiring is that of `amb rig` (app/codec/rig_command.cpp): a ControlLoop on
// a SimBackend playing the paper rig (speed follows the loop's speed
// command) or on the UdpBackend, the paper PID as the safe controller, swaps
// offered through the loop's mailbox, and a consumer thread draining the
// telemetry ring. Differences, because the daemon runs for days rather than
// seconds: the loop thread runs run_loop() until stop (not a fixed tick
// count) and publishes the RT policy it obtained as soon as it has it; the
// consumer feeds the StreamHub (decimated telemetry, rig_state events on
// every change of lifecycle, fault, controller or command).
//
// Safety (issue 12): on the simulated rig the loop runs under
// Pacing::kSimulated -- rig time advances one tick per computed tick, so a
// loaded host makes the simulation fall behind wall time (reported as the
// real-time factor) instead of holding the current across missed periods;
// the simulated rig has touchdown bearings, so a touchdown is recoverable by
// clear_fault + levitate. Hardware (udp) keeps the strict deadline and a
// watchdog on missed time. Every swap is followed by the loop's trial window
// (fallback to the previous controller on orbit growth, in the RT thread).
// The consumer turns the loop's flags into rig events (EventLog): trips,
// swaps, fallbacks.
//
// Threads: the loop thread (never locks), the consumer thread, and HTTP
// handler threads calling command/offer/state. The loop's command and
// mailbox sides are single-producer, so the daemon side is serialised by
// mutex_ (never taken by the loop thread).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <span>
#include <thread>

#include "daemon/rig/event_log.hpp"
#include "daemon/stream/hub.hpp"
#include "rt/bridge/spsc_ring.hpp"
#include "rt/loop/loop.hpp"
#include "numerics/design/rotor/controller.hpp"

namespace amb::daemon {

struct LiveRigOptions {
  std::string io = "sim";  ///< "sim" | "udp"
  std::string peer_address = "127.0.0.1";
  int peer_port = 0;
  bool levitate_at_start = false;
  /// Consecutive overrunning ticks that trip the watchdog while levitated
  /// (the loop's default is 3; a shared machine without isolated cores may
  /// need more to levitate at all, see docs/PERFORMANCE.md "Daemon").
  int watchdog_overruns = loop::LoopConfig{}.watchdog_overruns;
  loop::RtPolicyRequest policy{};
  /// io = sim: the rig's truth (frf_request "rig": kx/ki scales, delay,
  /// noise, seed) and the disk unbalance.
  nlohmann::json sim_rig = nlohmann::json::object();
  double unbalance_kg_m = 0.0;
  /// io = sim: touchdown bearing gap of the simulated rig (the loop trips at
  /// its 0.25 mm clearance first).
  double touchdown_gap_m = 0.3e-3;
  /// Trial window after each swap (0: off) and its bounds (rt/loop/loop.hpp).
  double trial_window_s = 10.0;
  double trial_orbit_fraction = 0.6;
  double trial_growth_factor = 4.0;
  /// `stop`: deceleration of the speed ramp before the rotor is set down.
  double stop_decel_rpm_s = 1000.0;
  /// io = udp: watchdog on missed time (rt/loop/loop.hpp).
  double watchdog_max_gap_s = 1e-3;
  double watchdog_missed_fraction = 0.1;
};

class LiveRig {
 public:
  LiveRig(LiveRigOptions options, StreamHub& hub);
  ~LiveRig();
  LiveRig(const LiveRig&) = delete;
  LiveRig& operator=(const LiveRig&) = delete;

  /// Configures the loop with `safe` (its PID part) as the safe controller
  /// under `safe_id`, and starts the loop and consumer threads.
  void start(const design::rotor::Controller& safe, std::uint32_t safe_id, const std::string& safe_name);
  void stop();

  /// Where rig events go (trips, swaps, fallbacks, commands); may be null.
  void set_event_log(EventLog* log) noexcept { events_ = log; }

  /// Lift off (and cancel a stop).
  void levitate();
  /// Ramp the speed down at stop_decel_rpm_s, set the rotor down at rest.
  void stop_rotor();
  /// Set the rotor down now: speed set-point and control currents zero.
  void emergency_stop();
  void set_speed_rpm(double rpm);
  void clear_fault();
  /// Offers a controller (validated against the loop); the loop takes it at
  /// its next tick. Never waits: confirm with active_controller_id().
  void offer(const design::rotor::Controller& controller, std::uint32_t id, const std::string& name);
  [[nodiscard]] std::uint32_t active_controller_id() const noexcept { return loop_.status().active_controller_id; }
  [[nodiscard]] std::uint32_t safe_controller_id() const noexcept { return safe_id_; }
  [[nodiscard]] double speed_rpm() const noexcept;
  [[nodiscard]] bool deadline_paced() const noexcept { return pacing_ == loop::Pacing::kDeadline; }
  /// p99.9 of the wake latency and of the compute time so far [s].
  [[nodiscard]] std::pair<double, double> timing_p999_s() const noexcept;

  /// docs/API.md rig state.
  [[nodiscard]] nlohmann::json state() const;
  [[nodiscard]] std::string lifecycle() const;
  [[nodiscard]] const std::string& backend() const noexcept { return options_.io; }
  /// The policy summary (empty until the loop thread applied it).
  [[nodiscard]] nlohmann::json policy() const;

  /// A rig-time run owns the rig while set (rig commands answer 409).
  void set_owner(std::optional<std::int64_t> run_id);
  [[nodiscard]] std::optional<std::int64_t> owner() const;

  [[nodiscard]] const loop::LoopStats& stats() const noexcept { return stats_; }

  // ---- for a campaign on the live rig (daemon/rig/live_driver.hpp) ----
  /// Every telemetry frame from now on is copied into `tap` as well (by the
  /// consumer thread; the campaign thread pops). nullptr closes the tap.
  void set_tap(std::shared_ptr<bridge::SpscRing<loop::TelemetryFrame>> tap);
  /// The speed set-point and the excitation of the loop command, levitation
  /// and fault requests unchanged.
  void campaign_command(double speed_command_rad_s, const loop::Excitation& excitation);
  [[nodiscard]] loop::LoopCommand command() const;
  [[nodiscard]] loop::LoopStatus status() const noexcept { return loop_.status(); }
  std::span<double> excitation_table(int slot) noexcept { return loop_.excitation_table(slot); }
  [[nodiscard]] int excitation_slot_in_use() const noexcept { return loop_.excitation_slot_in_use(); }
  [[nodiscard]] double period_s() const noexcept { return loop_.config().period_s(); }
  [[nodiscard]] double amplifier_limit_A() const noexcept { return loop_.config().amplifier_limit_A; }

 private:
  void consume();
  void publish_state_if_changed(bool force);
  void note_frames(const loop::TelemetryFrame* frames, std::size_t n);
  void note_counters();
  void update_realtime_factor();
  void record(const std::string& kind, const std::string& severity, const std::string& cause, nlohmann::json detail,
              std::optional<std::uint32_t> controller_id = std::nullopt);
  [[nodiscard]] std::string controller_name(std::uint32_t id) const;

  LiveRigOptions options_;
  StreamHub& hub_;
  std::unique_ptr<loop::IoBackend> backend_;
  loop::ControlLoop loop_;
  loop::LoopStats stats_;
  std::atomic<bool> stop_{false}, started_{false};
  std::thread loop_thread_, consumer_thread_;

  mutable std::mutex mutex_;  // daemon side of the loop; the fields below
  loop::LoopCommand cmd_{};
  std::map<std::uint32_t, std::string> names_;
  std::optional<std::int64_t> owner_;
  loop::RtPolicyReport policy_{};
  bool policy_ready_ = false;

  std::atomic<double> speed_rad_s_{0.0};
  loop::Pacing pacing_ = loop::Pacing::kDeadline;
  std::uint32_t safe_id_ = 0;
  EventLog* events_ = nullptr;
  // consumer thread: what the event log has seen of the loop's counters
  std::uint64_t seen_trips_ = 0, seen_swaps_ = 0, seen_fallbacks_ = 0;
  std::uint64_t rtf_ticks_ = 0;
  std::int64_t rtf_lag_ns_ = 0;
  std::chrono::steady_clock::time_point rtf_at_{};
  std::atomic<double> realtime_factor_{1.0};
  std::mutex tap_mutex_;  // consumer thread and set_tap only (never the loop thread)
  std::shared_ptr<bridge::SpscRing<loop::TelemetryFrame>> tap_;
  nlohmann::json last_published_;  // consumer thread only
};

}  // namespace amb::daemon
