// The 10 kHz rig loop: lifecycle, interlocks, controller swaps, telemetry, and
// the driver that runs it against a real or a virtual clock.
//
// Two pieces:
//  - ControlLoop is the tick body. One tick = take the newest command, maybe swap
//    the controller (bumpless, rt/control/controller.hpp), read sensors, check
//    interlocks, step the controller, write currents, push one telemetry frame.
//    It holds everything preallocated at configure(); tick() is noexcept and
//    allocation-free (tested with the counting allocator).
//  - run_loop<Clock>() is the driver: sleep to the absolute deadline, tick,
//    deadline += period; when a tick ends after the next deadline it counts the
//    missed periods and skips ahead to the first future deadline (cyclictest).
//    Wake latency and compute time go to preallocated histograms. The same
//    template runs under MonotonicClock (real time) and VirtualClock (as fast
//    as possible): one code path, only the clock differs (DESIGN.md §1).
//
// Lifecycle (explicit state machine, DESIGN.md §1):
//   kUnconfigured --configure()--> kConfigured --levitate--> kLevitated
//   kLevitated --levitate=false--> kConfigured
//   kConfigured / kLevitated --interlock--> kFault (latched)
//   kFault --clear request--> kLevitated if still levitating and asked to,
//                             else kConfigured
// In kConfigured the loop reads sensors and writes zero control current (rotor
// resting on its touchdown bearings).
//
// Interlocks (DESIGN.md §3: safety lives in the loop) are evaluated every tick
// on the frame just read, before the controller runs, so a trip acts on the
// command of the same tick:
//  - touchdown: |bearing displacement| > touchdown_clearance_m on any axis,
//    armed once the rotor has lifted off (all |x| < liftoff_arm_fraction *
//    clearance); not lifted off within liftoff_timeout_s is a fault too;
//  - over-current: |measured coil current| > amplifier_limit_A;
//  - watchdog (deadline pacing, i.e. hardware): watchdog_overruns consecutive
//    overrunning ticks, and -- when configured -- missed time: one gap between
//    executed ticks longer than watchdog_max_gap_s (the current was held that
//    long), or a missed fraction of periods over watchdog_window_s above
//    watchdog_missed_fraction. Under simulated pacing (run_loop's
//    Pacing::kSimulated) no period is ever missed in rig time, so it never trips;
//  - invalid data: a backend error or a non-finite displacement or current;
//  - the controller returning an error status.
//
// Test excitation (the FRF campaigns of numerics/campaign): the command may carry an
// Excitation, added to one axis's control current after the controller, only
// while levitating (never in kConfigured or kFault). A sine is evaluated from
// the tick index, A sin(2 pi f (k - k0) T + phi), so its phase does not drift
// over a record however long; a table (a multisine period, precomputed off
// the RT path) is played periodically from one of two preallocated slots, so
// the daemon can fill one slot while the loop plays the other. The excitation
// is part of the current written and of TelemetryFrame::current_A (the plant
// input u of G = Y U^+), and is also reported alone in excitation_A.
// A trip latches the first cause (and ORs every cause seen into a bit set),
// commands speed zero, and hands the currents to the safe PID with the active
// controller's integrator carried over (bumpless), retiring the active one.
// Exception: without a valid measurement no controller can act, so a sensor
// fault sets the control currents to zero (the rotor lands on its touchdown
// bearings, which is what they are for).
//
// Stop (LoopCommand::stop): kRamp ramps the speed set-point from the measured
// speed down to zero at stop_decel_rad_s2 and delevitates once the shaft is
// below rest_speed_rad_s; kEmergency delevitates at once (speed set-point
// zero, control currents zero: the rotor lands on its touchdown bearings).
// While a stop is commanded the loop does not lift off again; a command with
// stop = kNone and levitate = true does.
//
// Trial window (trial_window_s > 0): after each swap the loop keeps the
// controller it replaced (the last known-good one) and watches, before the
// controller runs, the envelope of the bearing displacements (peak hold with
// envelope_time_constant_s decay) and the controller's saturation. When the
// envelope exceeds trial_orbit_fraction of the touchdown clearance, or grows
// beyond trial_growth_factor times its value at the swap (floored at
// trial_growth_floor_fraction of the clearance), or the output stays saturated
// for trial_saturation_s, it falls back -- bumplessly, in the same tick -- to
// the kept controller, retires the new one and counts a fallback with its
// cause (LoopStatus, kFlagFallback). When the window ends quietly the kept
// controller is retired. A trip during a trial hands over to the safe PID as
// always. All of these default to off (0) so that campaigns and the CLI run
// the loop exactly as before; ambd turns them on for the live rig.
//
// Threads: tick() runs on the loop thread only. configure() only while no
// tick runs. command(), offer_controller(), collect_retired() and the
// telemetry consumer belong to one daemon thread. status() and the counters
// may be read from anywhere.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <limits>
#include <memory>
#include <span>
#include <thread>
#include <vector>

#include "rt/bridge/spsc_ring.hpp"
#include "rt/core/units.hpp"
#include "rt/bridge/triple_buffer.hpp"
#include "rt/control/controller.hpp"
#include "rt/loop/clock.hpp"
#include "rt/loop/controller_mailbox.hpp"
#include "rt/loop/histogram.hpp"
#include "rt/loop/io_backend.hpp"
#include "rt/loop/rt_policy.hpp"

namespace amb::loop {

enum class LifecycleState : std::uint8_t { kUnconfigured, kConfigured, kLevitated, kFault };

enum class FaultCause : std::uint8_t {
  kNone = 0,
  kTouchdown,        ///< |x| beyond the touchdown clearance
  kOverCurrent,      ///< |i| beyond the amplifier limit
  kWatchdog,         ///< too many consecutive overruns
  kSensorFault,      ///< read error or non-finite sensor data
  kActuatorFault,    ///< write error
  kControllerFault,  ///< controller returned an error
  kLiftoffTimeout,   ///< not lifted off within the timeout
};

/// Why a trial window fell back to the previous controller.
enum class FallbackCause : std::uint8_t {
  kNone = 0,
  kOrbit,       ///< envelope beyond trial_orbit_fraction of the clearance
  kGrowth,      ///< envelope grew beyond trial_growth_factor x its value at the swap
  kSaturation,  ///< output saturated for trial_saturation_s
};

/// How the loop stops the rotor (LoopCommand::stop).
enum class StopMode : std::uint8_t {
  kNone = 0,
  kRamp,       ///< ramp the speed down, delevitate at rest
  kEmergency,  ///< delevitate now
};

[[nodiscard]] constexpr std::uint32_t fault_bit(FaultCause c) noexcept {
  return c == FaultCause::kNone ? 0u : (1u << static_cast<unsigned>(c));
}
const char* to_string(LifecycleState s) noexcept;
const char* to_string(FaultCause c) noexcept;
const char* to_string(FallbackCause c) noexcept;
const char* to_string(StopMode m) noexcept;

struct LoopConfig {
  std::int64_t period_ns = 100'000;     ///< 10 kHz
  double touchdown_clearance_m = 0.25e-3;
  double amplifier_limit_A = 3.0;
  int watchdog_overruns = 3;            ///< consecutive overruns that trip
  double watchdog_max_gap_s = 0.0;      ///< a gap between executed ticks beyond this trips (0: off)
  double watchdog_missed_fraction = 0.0;  ///< missed share of periods over the window that trips (0: off)
  double watchdog_window_s = 0.1;       ///< window of watchdog_missed_fraction
  double stop_decel_rad_s2 = 104.71975511965977;  ///< kRamp deceleration (1,000 rpm/s)
  double rest_speed_rad_s = rpm_to_rad_s(30.0);  ///< kRamp delevitates below this
  double trial_window_s = 0.0;          ///< trial after each swap (0: off)
  double trial_orbit_fraction = 0.6;    ///< of touchdown_clearance_m
  double trial_growth_factor = 4.0;     ///< envelope / envelope at the swap
  double trial_growth_floor_fraction = 0.04;  ///< of the clearance: floor of the swap-time envelope
  double trial_saturation_s = 0.02;     ///< continuous saturation that falls back
  double envelope_time_constant_s = 0.05;  ///< decay of the displacement peak hold
  double liftoff_arm_fraction = 0.5;    ///< touchdown interlock armed below this fraction of the clearance
  double liftoff_timeout_s = 1.0;
  std::size_t telemetry_capacity = 16384;  ///< frames (power of two), 1.6 s at 10 kHz
  std::size_t retire_capacity = 16;
  std::size_t excitation_table_capacity = 0;  ///< samples per excitation table slot (0 = no tables)

  [[nodiscard]] double period_s() const noexcept { return static_cast<double>(period_ns) * 1e-9; }
};

/// A test signal added to one axis's control current (see the header).
struct Excitation {
  enum class Kind : std::uint8_t { kOff, kSine, kTable } kind = Kind::kOff;
  int channel = 0;                 ///< axis 0..3 (A x, A y, B x, B y)
  double amplitude_A = 0.0;        ///< sine: peak; table: scale of the table values
  double frequency_hz = 0.0;       ///< kSine
  double phase_rad = 0.0;          ///< kSine: A sin(2 pi f (k - start_tick) T + phase)
  int table_slot = 0;              ///< kTable: 0 or 1
  std::int64_t table_length = 0;   ///< kTable: period in samples, 1 .. capacity
  std::int64_t start_tick = 0;     ///< on for start_tick <= k < end_tick
  std::int64_t end_tick = std::numeric_limits<std::int64_t>::max();
};

/// Newest-wins command from the daemon. Requests that must not be lost when a
/// newer command overwrites an older one are counters: the loop acts when the
/// value differs from the last one it saw.
struct LoopCommand {
  bool levitate = false;
  double speed_command_rad_s = 0.0;
  std::uint64_t clear_fault_request = 0;  ///< increment to clear a latched fault
  Excitation excitation{};                 ///< validated by the loop: a bad one is ignored (kOff)
  StopMode stop = StopMode::kNone;         ///< see the header; overrides levitate while set
};

/// status_flags bits of a TelemetryFrame.
enum TelemetryFlag : std::uint32_t {
  kFlagSaturated = 1u << 0,   ///< controller output at a limit
  kFlagFault = 1u << 1,       ///< a fault is latched
  kFlagSwapped = 1u << 2,     ///< a new controller took over at this tick
  kFlagOverrun = 1u << 3,     ///< the previous tick overran (periods were skipped)
  kFlagLevitating = 1u << 4,  ///< control currents are being applied
  kFlagTripped = 1u << 5,     ///< an interlock tripped in this tick
  kFlagIoError = 1u << 6,     ///< a backend call failed in this tick
  kFlagArmed = 1u << 7,       ///< touchdown interlock armed
  kFlagFallback = 1u << 8,    ///< a trial window fell back to the previous controller at this tick
  kFlagTrial = 1u << 9,       ///< a trial window is running
  kFlagStopping = 1u << 10,   ///< a stop (ramp or emergency) is commanded
};

/// One per tick, through the telemetry ring (drop + count when full).
struct TelemetryFrame {
  std::uint64_t tick = 0;
  double t_s = 0.0;
  double speed_rad_s = 0.0;
  double speed_command_rad_s = 0.0;
  std::array<double, kAxes> displacement_m{};            ///< bearing sensors A x, A y, B x, B y
  std::array<double, kMonitoredChannels> monitored_m{};  ///< 3 planes x (x, y)
  std::array<double, kAxes> current_A{};                 ///< currents written (control + excitation)
  double excitation_A = 0.0;                             ///< the excitation part (on Excitation::channel)
  std::uint32_t controller_id = 0;
  std::uint32_t status_flags = 0;
  LifecycleState lifecycle = LifecycleState::kUnconfigured;
  FaultCause fault_cause = FaultCause::kNone;
};

/// What the driver tells the body about timing.
struct TickTiming {
  std::int64_t tick = 0;              ///< scheduled tick index k (skipped ticks are not executed)
  std::int64_t t_ns = 0;              ///< k * period, since the start of the run
  std::uint32_t consecutive_overruns = 0;
  bool overran = false;               ///< the previous executed tick overran
  std::int64_t missed_periods = 0;    ///< deadlines skipped just before this tick
};

/// Thread-safe snapshot for /health.
struct LoopStatus {
  LifecycleState lifecycle = LifecycleState::kUnconfigured;
  FaultCause fault_cause = FaultCause::kNone;
  std::uint32_t fault_bits = 0;
  std::uint32_t active_controller_id = 0;
  std::uint64_t ticks = 0, swaps = 0, trips = 0, telemetry_dropped = 0;
  std::uint64_t fallbacks = 0;
  FallbackCause last_fallback_cause = FallbackCause::kNone;
  std::uint32_t last_fallback_from_id = 0;  ///< the controller the last fallback retired
  bool trial_active = false;
  std::uint32_t trial_previous_id = 0;      ///< the kept controller while a trial runs
  double trial_remaining_s = 0.0;
  StopMode stop = StopMode::kNone;
};

class ControlLoop {
 public:
  ControlLoop() = default;
  ~ControlLoop();
  ControlLoop(const ControlLoop&) = delete;
  ControlLoop& operator=(const ControlLoop&) = delete;

  // ---- configuration (not concurrently with tick) ----

  /// Validates the configuration, allocates the rings and takes the safe PID
  /// (the fallback of every trip, kind kPid) as the active controller.
  /// kUnconfigured/kConfigured -> kConfigured. Throws ConfigError.
  void configure(const LoopConfig& config, IoBackend& io, std::unique_ptr<control::Controller> safe_pid);

  /// Throws ConfigError unless `c` fits this loop: sample time equal to the
  /// period, every channel limit within +-amplifier_limit_A.
  void validate_controller(const control::Controller& c) const;

  // ---- daemon thread ----

  void command(const LoopCommand& cmd) noexcept { commands_.write(cmd); }
  /// validate_controller(), then hand over; takes effect at the start of the
  /// next tick that accepts swaps (kConfigured or kLevitated, not kFault).
  /// Returns false when a previously offered controller had not been taken
  /// yet; it was superseded and has been deleted.
  bool offer_controller(std::unique_ptr<control::Controller> c);
  /// Deletes controllers the loop has retired.
  std::size_t collect_retired() { return mailbox_ ? mailbox_->collect() : 0; }
  bridge::SpscRing<TelemetryFrame>& telemetry() noexcept { return *telemetry_; }
  /// Excitation table slot (0 or 1) to fill before commanding it; write only
  /// a slot that excitation_slot_in_use() does not report. Empty without
  /// tables (LoopConfig::excitation_table_capacity = 0).
  std::span<double> excitation_table(int slot) noexcept;
  /// The slot a table excitation plays now, -1 when none.
  [[nodiscard]] int excitation_slot_in_use() const noexcept { return slot_in_use_.load(std::memory_order_acquire); }

  // ---- any thread ----

  [[nodiscard]] LoopStatus status() const noexcept;
  [[nodiscard]] const LoopConfig& config() const noexcept { return config_; }

  // ---- loop thread ----

  /// One tick; see the header comment for the order of operations.
  void tick(const TickTiming& timing) noexcept;

  /// The controller in charge (loop thread, or while stopped).
  [[nodiscard]] const control::Controller& active_controller() const noexcept { return *active_; }
  [[nodiscard]] const control::Controller& safe_controller() const noexcept { return *safe_; }

 private:
  void trip(FaultCause cause, std::uint32_t& flags) noexcept;
  void apply_command(double t_s) noexcept;
  void take_swap(double t_s, std::uint32_t& flags) noexcept;
  [[nodiscard]] bool read_and_check(const TickTiming& timing, double t_s, std::uint32_t& flags) noexcept;
  void check_watchdog(const TickTiming& timing, std::uint32_t& flags) noexcept;
  void watch_trial(double t_s, std::uint32_t& flags) noexcept;
  void step_controller(std::uint32_t& flags) noexcept;
  [[nodiscard]] double add_excitation(std::int64_t tick) noexcept;
  void write_actuators(double t_s, std::uint32_t& flags) noexcept;
  void publish(const TickTiming& timing, double t_s, double excitation, std::uint32_t flags) noexcept;
  void retire_or_orphan(control::Controller* c) noexcept;
  void end_trial() noexcept;
  [[nodiscard]] double excitation_value(std::int64_t k) noexcept;
  void set_lifecycle(LifecycleState s) noexcept { lifecycle_.store(s, std::memory_order_relaxed); }
  [[nodiscard]] LifecycleState lifecycle() const noexcept { return lifecycle_.load(std::memory_order_relaxed); }
  static void bump(std::atomic<std::uint64_t>& a) noexcept {
    a.store(a.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  }

  LoopConfig config_{};
  IoBackend* io_ = nullptr;
  std::unique_ptr<control::Controller> safe_;
  control::Controller* active_ = nullptr;  // == safe_.get() or owned by the loop
  std::array<control::Controller*, 4> orphans_{};  // retired but the queue was full (never expected)
  std::unique_ptr<ControllerMailbox> mailbox_;
  std::unique_ptr<bridge::SpscRing<TelemetryFrame>> telemetry_;
  std::array<std::vector<double>, 2> excitation_tables_{};
  std::atomic<int> slot_in_use_{-1};
  bridge::TripleBuffer<LoopCommand> commands_{};

  // loop-thread state
  LoopCommand cmd_{};
  std::uint64_t clear_seen_ = 0;
  bool levitating_ = false;
  bool armed_ = false;
  StopMode stop_seen_ = StopMode::kNone;
  double stop_ramp_rad_s_ = 0.0;
  double applied_speed_rad_s_ = 0.0;
  double watchdog_missed_ = 0.0;            // decaying count of missed periods
  double envelope_m_ = 0.0, envelope_decay_ = 0.0;
  control::Controller* trial_previous_ = nullptr;  // kept while a trial runs (may be safe_)
  double trial_end_s_ = 0.0, trial_baseline_m_ = 0.0;
  std::int64_t saturated_ticks_ = 0;
  StepStatus last_step_ = StepStatus::kOk;
  double liftoff_deadline_s_ = 0.0;
  SensorFrame sensors_{};
  CurrentFrame currents_{};
  control::AxisVector y_ = control::AxisVector::Zero(), u_ = control::AxisVector::Zero();

  // shared, relaxed
  std::atomic<LifecycleState> lifecycle_{LifecycleState::kUnconfigured};
  std::atomic<FaultCause> fault_cause_{FaultCause::kNone};
  std::atomic<std::uint32_t> fault_bits_{0};
  std::atomic<std::uint32_t> active_id_{0};
  std::atomic<std::uint64_t> ticks_{0}, swaps_{0}, trips_{0}, fallbacks_{0};
  std::atomic<FallbackCause> last_fallback_cause_{FallbackCause::kNone};
  std::atomic<std::uint32_t> last_fallback_from_id_{0}, trial_previous_id_{0};
  std::atomic<bool> trial_active_{false};
  std::atomic<double> trial_remaining_s_{0.0};
  std::atomic<StopMode> stop_mode_{StopMode::kNone};
};

// ---------------------------------------------------------------------------
// The driver.

/// Timing statistics of a run; written by the loop thread, readable anywhere.
struct LoopStats {
  LatencyHistogram wake_latency_ns;  ///< wake time - deadline
  LatencyHistogram compute_ns;       ///< tick body duration (CLOCK_MONOTONIC, also under the virtual clock)
  std::atomic<std::uint64_t> ticks{0};            ///< executed
  std::atomic<std::uint64_t> overruns{0};         ///< ticks that ended after the next deadline
  std::atomic<std::uint64_t> missed_periods{0};   ///< deadlines skipped
  std::atomic<std::uint32_t> consecutive_overruns{0};
  std::atomic<std::uint32_t> max_consecutive_overruns{0};
  /// Pacing::kSimulated: how far rig time has fallen behind wall time in
  /// total (ns), and the ticks that ended late. Real-time factor over an
  /// interval = rig time advanced / (rig time advanced + lag added).
  std::atomic<std::int64_t> lag_ns{0};
  std::atomic<std::uint64_t> late_ticks{0};
};

/// How run_loop treats a tick that ends after the next deadline.
///  - kDeadline (hardware): the rig's time is wall time; skip the deadlines
///    already past (the held current covered them) and tell the body, whose
///    watchdog judges it.
///  - kSimulated (a simulated rig in real time): rig time advances one tick
///    per computed tick; when the host is late the next deadline is moved to
///    now, rig time falls behind wall time (LoopStats::lag_ns) and no period
///    is ever missed, so the host's scheduling never becomes physics.
enum class Pacing : std::uint8_t { kDeadline, kSimulated };

struct RunSummary {
  std::int64_t ticks_executed = 0;
  std::int64_t ticks_scheduled = 0;  ///< executed + skipped (may exceed n_ticks after a final overrun)
  std::int64_t start_ns = 0;         ///< clock time of tick 0's deadline
  std::int64_t end_ns = 0;           ///< deadline of the tick after the last one: start + scheduled * period
};

/// Runs `body.tick()` on the deadlines start, start + P, ... for the tick
/// indices first_tick .. first_tick + n_ticks - 1 (tick time t = k P, so a run
/// can continue where a previous one stopped), or until `*stop` becomes true.
/// Body needs `void tick(const TickTiming&) noexcept`. Never allocates.
template <class Clock, class Body>
RunSummary run_loop(Clock& clock, Body& body, std::int64_t period_ns, std::int64_t n_ticks, LoopStats& stats,
                    const std::atomic<bool>* stop = nullptr, std::int64_t first_tick = 0,
                    Pacing pacing = Pacing::kDeadline) noexcept {
  auto bump = [](auto& a, auto by) { a.store(a.load(std::memory_order_relaxed) + by, std::memory_order_relaxed); };
  RunSummary r;
  r.start_ns = clock.now_ns();
  std::int64_t next = r.start_ns;
  std::int64_t k = first_tick;
  const std::int64_t end_tick = first_tick + n_ticks;
  std::uint32_t consecutive = 0;
  bool overran = false;
  std::int64_t missed_before = 0;
  while (k < end_tick) {
    if (stop != nullptr && stop->load(std::memory_order_relaxed)) break;
    clock.sleep_until(next);
    stats.wake_latency_ns.record(clock.now_ns() - next);
    const std::int64_t c0 = monotonic_now_ns();
    body.tick(TickTiming{k, k * period_ns, consecutive, overran, missed_before});
    stats.compute_ns.record(monotonic_now_ns() - c0);
    bump(stats.ticks, std::uint64_t{1});
    ++r.ticks_executed;
    ++k;
    next += period_ns;
    missed_before = 0;
    const std::int64_t now = clock.now_ns();
    if (pacing == Pacing::kSimulated) {
      if (now > next) {
        bump(stats.lag_ns, now - next);
        bump(stats.late_ticks, std::uint64_t{1});
        next = now;
      }
      continue;
    }
    if (now > next) {
      // Late for the next deadline: skip every deadline already in the past.
      const std::int64_t missed = (now - next + period_ns - 1) / period_ns;
      k += missed;
      next += missed * period_ns;
      missed_before = missed;
      ++consecutive;
      overran = true;
      bump(stats.overruns, std::uint64_t{1});
      bump(stats.missed_periods, static_cast<std::uint64_t>(missed));
      if (consecutive > stats.max_consecutive_overruns.load(std::memory_order_relaxed))
        stats.max_consecutive_overruns.store(consecutive, std::memory_order_relaxed);
    } else {
      consecutive = 0;
      overran = false;
    }
    stats.consecutive_overruns.store(consecutive, std::memory_order_relaxed);
  }
  r.ticks_scheduled = k - first_tick;
  r.end_ns = r.start_ns + r.ticks_scheduled * period_ns;
  return r;
}

struct RealtimeRun {
  RtPolicyReport policy;
  RunSummary summary;
};

/// Starts a thread, applies `policy` to it, runs `body` under MonotonicClock
/// for `n_ticks` periods (or until *stop), joins and returns what policy was
/// obtained and the summary. Blocks the caller; allocation happens only
/// before the first tick (thread creation, policy report).
template <class Body>
RealtimeRun run_realtime(Body& body, std::int64_t period_ns, std::int64_t n_ticks, const RtPolicyRequest& policy,
                         LoopStats& stats, const std::atomic<bool>* stop = nullptr,
                         Pacing pacing = Pacing::kDeadline) {
  RealtimeRun out;
  std::thread t([&] {
    out.policy = apply_rt_policy(policy);
    MonotonicClock clock;
    out.summary = run_loop(clock, body, period_ns, n_ticks, stats, stop, 0, pacing);
  });
  t.join();
  return out;
}

}  // namespace amb::loop
