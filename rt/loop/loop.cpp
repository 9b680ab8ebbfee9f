#include "rt/loop/loop.hpp"

#include <cmath>
#include <string>

#include "rt/core/error.hpp"

namespace amb::loop {

using control::Controller;
using control::ControllerKind;

const char* to_string(LifecycleState s) noexcept {
  switch (s) {
    case LifecycleState::kUnconfigured: return "unconfigured";
    case LifecycleState::kConfigured: return "configured";
    case LifecycleState::kLevitated: return "levitated";
    case LifecycleState::kFault: return "fault";
  }
  return "unknown";
}

const char* to_string(FaultCause c) noexcept {
  switch (c) {
    case FaultCause::kNone: return "none";
    case FaultCause::kTouchdown: return "touchdown";
    case FaultCause::kOverCurrent: return "over_current";
    case FaultCause::kWatchdog: return "watchdog";
    case FaultCause::kSensorFault: return "sensor_fault";
    case FaultCause::kActuatorFault: return "actuator_fault";
    case FaultCause::kControllerFault: return "controller_fault";
    case FaultCause::kLiftoffTimeout: return "liftoff_timeout";
  }
  return "unknown";
}

const char* to_string(FallbackCause c) noexcept {
  switch (c) {
    case FallbackCause::kNone: return "none";
    case FallbackCause::kOrbit: return "orbit";
    case FallbackCause::kGrowth: return "growth";
    case FallbackCause::kSaturation: return "saturation";
  }
  return "unknown";
}

const char* to_string(StopMode m) noexcept {
  switch (m) {
    case StopMode::kNone: return "none";
    case StopMode::kRamp: return "ramp";
    case StopMode::kEmergency: return "emergency";
  }
  return "unknown";
}

ControlLoop::~ControlLoop() {
  // The loop is stopped: whatever it still holds is freed here, off the RT path.
  if (active_ != nullptr && active_ != safe_.get()) delete active_;
  if (trial_previous_ != nullptr && trial_previous_ != safe_.get() && trial_previous_ != active_) delete trial_previous_;
  for (auto* o : orphans_) delete o;
}

void ControlLoop::configure(const LoopConfig& config, IoBackend& io, std::unique_ptr<Controller> safe_pid) {
  if (lifecycle() == LifecycleState::kLevitated || lifecycle() == LifecycleState::kFault)
    throw ConfigError("", "configure() only when not levitated and not faulted");
  if (config.period_ns <= 0) throw ConfigError("/period_ns", "must be > 0");
  if (!(config.touchdown_clearance_m > 0.0)) throw ConfigError("/touchdown_clearance_m", "must be > 0");
  if (!(config.amplifier_limit_A > 0.0)) throw ConfigError("/amplifier_limit_A", "must be > 0");
  if (config.watchdog_overruns < 1) throw ConfigError("/watchdog_overruns", "must be >= 1");
  if (!(config.liftoff_arm_fraction > 0.0 && config.liftoff_arm_fraction <= 1.0))
    throw ConfigError("/liftoff_arm_fraction", "must be in (0, 1]");
  if (!(config.liftoff_timeout_s > 0.0)) throw ConfigError("/liftoff_timeout_s", "must be > 0");
  if (!(config.watchdog_max_gap_s >= 0.0)) throw ConfigError("/watchdog_max_gap_s", "must be >= 0");
  if (!(config.watchdog_missed_fraction >= 0.0 && config.watchdog_missed_fraction < 1.0))
    throw ConfigError("/watchdog_missed_fraction", "must be in [0, 1)");
  if (!(config.watchdog_window_s > 0.0)) throw ConfigError("/watchdog_window_s", "must be > 0");
  if (!(config.stop_decel_rad_s2 > 0.0)) throw ConfigError("/stop_decel_rad_s2", "must be > 0");
  if (!(config.rest_speed_rad_s > 0.0)) throw ConfigError("/rest_speed_rad_s", "must be > 0");
  if (!(config.trial_window_s >= 0.0)) throw ConfigError("/trial_window_s", "must be >= 0");
  if (!(config.trial_orbit_fraction > 0.0 && config.trial_orbit_fraction <= 1.0))
    throw ConfigError("/trial_orbit_fraction", "must be in (0, 1]");
  if (!(config.trial_growth_factor > 1.0)) throw ConfigError("/trial_growth_factor", "must be > 1");
  if (!(config.trial_growth_floor_fraction > 0.0 && config.trial_growth_floor_fraction < 1.0))
    throw ConfigError("/trial_growth_floor_fraction", "must be in (0, 1)");
  if (!(config.trial_saturation_s > 0.0)) throw ConfigError("/trial_saturation_s", "must be > 0");
  if (!(config.envelope_time_constant_s > 0.0)) throw ConfigError("/envelope_time_constant_s", "must be > 0");
  if (config.retire_capacity < ControllerMailbox::kReservedRetireSlots + 2)
    throw ConfigError("/retire_capacity", "too small");
  if (!safe_pid) throw ConfigError("/safe_controller", "a safe PID controller is required");
  if (safe_pid->kind() != ControllerKind::kPid) throw ConfigError("/safe_controller", "must be a PID controller");

  const LoopConfig previous = config_;
  config_ = config;
  try {
    validate_controller(*safe_pid);
  } catch (...) {
    config_ = previous;
    throw;
  }
  auto telemetry = std::make_unique<bridge::SpscRing<TelemetryFrame>>(config.telemetry_capacity);
  auto mailbox = std::make_unique<ControllerMailbox>(config.retire_capacity);
  for (auto& t : excitation_tables_) t.assign(config.excitation_table_capacity, 0.0);
  slot_in_use_.store(-1, std::memory_order_release);

  if (active_ != nullptr && active_ != safe_.get()) delete active_;
  if (trial_previous_ != nullptr && trial_previous_ != safe_.get() && trial_previous_ != active_) delete trial_previous_;
  trial_previous_ = nullptr;
  trial_active_.store(false, std::memory_order_relaxed);
  io_ = &io;
  safe_ = std::move(safe_pid);
  active_ = safe_.get();
  mailbox_ = std::move(mailbox);
  telemetry_ = std::move(telemetry);
  cmd_ = LoopCommand{};
  clear_seen_ = 0;
  levitating_ = false;
  armed_ = false;
  stop_seen_ = StopMode::kNone;
  stop_mode_.store(StopMode::kNone, std::memory_order_relaxed);
  applied_speed_rad_s_ = 0.0;
  watchdog_missed_ = 0.0;
  envelope_m_ = 0.0;
  envelope_decay_ = std::exp(-config.period_s() / config.envelope_time_constant_s);
  saturated_ticks_ = 0;
  last_step_ = StepStatus::kOk;
  active_id_.store(active_->id(), std::memory_order_relaxed);
  fault_cause_.store(FaultCause::kNone, std::memory_order_relaxed);
  fault_bits_.store(0, std::memory_order_relaxed);
  set_lifecycle(LifecycleState::kConfigured);
}

std::span<double> ControlLoop::excitation_table(int slot) noexcept {
  if (slot < 0 || slot > 1) return {};
  return {excitation_tables_[static_cast<std::size_t>(slot)]};
}

double ControlLoop::excitation_value(std::int64_t k) noexcept {
  const Excitation& e = cmd_.excitation;
  int slot = -1;
  double v = 0.0;
  if (e.kind != Excitation::Kind::kOff && e.channel >= 0 && e.channel < kAxes && k >= e.start_tick &&
      k < e.end_tick && std::isfinite(e.amplitude_A)) {
    const auto n = k - e.start_tick;
    if (e.kind == Excitation::Kind::kSine && std::isfinite(e.frequency_hz) && std::isfinite(e.phase_rad)) {
      // Phase from the integer tick count: no accumulated rounding over a record.
      const double cycles = e.frequency_hz * (static_cast<double>(n) * config_.period_s());
      v = e.amplitude_A * std::sin(2.0 * kPi * (cycles - std::floor(cycles)) + e.phase_rad);
    } else if (e.kind == Excitation::Kind::kTable && (e.table_slot == 0 || e.table_slot == 1) && e.table_length > 0 &&
               static_cast<std::size_t>(e.table_length) <= excitation_tables_[static_cast<std::size_t>(e.table_slot)].size()) {
      slot = e.table_slot;
      v = e.amplitude_A * excitation_tables_[static_cast<std::size_t>(slot)][static_cast<std::size_t>(n % e.table_length)];
    }
  }
  if (slot_in_use_.load(std::memory_order_relaxed) != slot) slot_in_use_.store(slot, std::memory_order_release);
  return v;
}

void ControlLoop::validate_controller(const Controller& c) const {
  const double T = config_.period_s();
  if (std::abs(c.params.ts_s - T) > 1e-9 * T)
    throw ConfigError("/ts_s", "controller sample time " + std::to_string(c.params.ts_s) + " s differs from the loop period " +
                                   std::to_string(T) + " s");
  const auto& l = c.params.parts.limits;
  for (int i = 0; i < kAxes; ++i)
    if (l.u_min_A[i] < -config_.amplifier_limit_A || l.u_max_A[i] > config_.amplifier_limit_A)
      throw ConfigError("/limits/" + std::to_string(i), "command limits exceed the amplifier limit");
}

bool ControlLoop::offer_controller(std::unique_ptr<Controller> c) {
  if (!mailbox_) throw ConfigError("", "loop not configured");
  if (!c) throw ConfigError("", "null controller");
  validate_controller(*c);
  return mailbox_->offer(std::move(c));
}

LoopStatus ControlLoop::status() const noexcept {
  LoopStatus s;
  s.lifecycle = lifecycle();
  s.fault_cause = fault_cause_.load(std::memory_order_relaxed);
  s.fault_bits = fault_bits_.load(std::memory_order_relaxed);
  s.active_controller_id = active_id_.load(std::memory_order_relaxed);
  s.ticks = ticks_.load(std::memory_order_relaxed);
  s.swaps = swaps_.load(std::memory_order_relaxed);
  s.trips = trips_.load(std::memory_order_relaxed);
  s.telemetry_dropped = telemetry_ ? telemetry_->dropped() : 0;
  s.fallbacks = fallbacks_.load(std::memory_order_relaxed);
  s.last_fallback_cause = last_fallback_cause_.load(std::memory_order_relaxed);
  s.last_fallback_from_id = last_fallback_from_id_.load(std::memory_order_relaxed);
  s.trial_active = trial_active_.load(std::memory_order_relaxed);
  s.trial_previous_id = trial_previous_id_.load(std::memory_order_relaxed);
  s.trial_remaining_s = trial_remaining_s_.load(std::memory_order_relaxed);
  s.stop = stop_mode_.load(std::memory_order_relaxed);
  return s;
}

void ControlLoop::retire_or_orphan(Controller* c) noexcept {
  if (c == nullptr || c == safe_.get()) return;
  if (mailbox_->retire(c)) return;
  for (auto*& o : orphans_) {
    if (o == nullptr) {
      o = c;
      return;
    }
  }
  // Four orphans and a full retire queue cannot happen with the mailbox's
  // reservation (two swaps per collect() at most); keep the pointer rather
  // than free it on the RT thread: the last slot is overwritten only then.
  orphans_.back() = c;
}

void ControlLoop::end_trial() noexcept {
  trial_previous_ = nullptr;
  trial_active_.store(false, std::memory_order_relaxed);
  trial_previous_id_.store(0, std::memory_order_relaxed);
  trial_remaining_s_.store(0.0, std::memory_order_relaxed);
}

void ControlLoop::trip(FaultCause cause, std::uint32_t& flags) noexcept {
  fault_bits_.store(fault_bits_.load(std::memory_order_relaxed) | fault_bit(cause), std::memory_order_relaxed);
  if (lifecycle() == LifecycleState::kFault) return;  // already latched: keep the first cause
  fault_cause_.store(cause, std::memory_order_relaxed);
  set_lifecycle(LifecycleState::kFault);
  bump(trips_);
  flags |= kFlagTripped;
  if (trial_previous_ != nullptr) {
    if (trial_previous_ != active_) retire_or_orphan(trial_previous_);
    end_trial();
  }
  if (active_ != safe_.get()) {
    control::carry_over(*active_, *safe_);
    retire_or_orphan(active_);
    active_ = safe_.get();
    active_id_.store(active_->id(), std::memory_order_relaxed);
  }
}

// Commands and lifecycle transitions.
void ControlLoop::apply_command(double t_s) noexcept {
  if (commands_.take()) cmd_ = commands_.front();
  if (cmd_.clear_fault_request != clear_seen_) {
    clear_seen_ = cmd_.clear_fault_request;
    if (lifecycle() == LifecycleState::kFault) {
      fault_cause_.store(FaultCause::kNone, std::memory_order_relaxed);
      fault_bits_.store(0, std::memory_order_relaxed);
      const bool keep = levitating_ && cmd_.levitate && cmd_.stop == StopMode::kNone;
      set_lifecycle(keep ? LifecycleState::kLevitated : LifecycleState::kConfigured);
      if (!keep) levitating_ = false;
    }
  }
  if (cmd_.stop != stop_seen_) {
    // A new stop starts its ramp from the speed the shaft has now.
    if (cmd_.stop == StopMode::kRamp) stop_ramp_rad_s_ = std::fmax(applied_speed_rad_s_, sensors_.speed_rad_s);
    stop_seen_ = cmd_.stop;
    stop_mode_.store(cmd_.stop, std::memory_order_relaxed);
  }
  bool want_levitation = cmd_.levitate && cmd_.stop == StopMode::kNone;
  if (cmd_.stop == StopMode::kRamp) {
    stop_ramp_rad_s_ = std::fmax(0.0, stop_ramp_rad_s_ - config_.stop_decel_rad_s2 * config_.period_s());
    // Levitation is kept until the shaft is at rest, then the rotor is set down.
    want_levitation = levitating_ && !(stop_ramp_rad_s_ <= 0.0 && sensors_.speed_rad_s < config_.rest_speed_rad_s);
  }
  if (lifecycle() == LifecycleState::kConfigured && want_levitation) {
    // Lift-off: start the active controller from a clean state.
    active_->state.parts.pid = control::PidState{};
    active_->state.parts.ss.reset();
    levitating_ = true;
    armed_ = false;
    liftoff_deadline_s_ = t_s + config_.liftoff_timeout_s;
    set_lifecycle(LifecycleState::kLevitated);
  } else if (!want_levitation && levitating_ && (cmd_.stop != StopMode::kNone || lifecycle() == LifecycleState::kLevitated)) {
    // Delevitation (a stop also drops the safe PID's hold while a fault is latched).
    levitating_ = false;
    if (lifecycle() == LifecycleState::kLevitated) set_lifecycle(LifecycleState::kConfigured);
  }
}

// Controller swap at the tick boundary (never while a fault is latched). With
// a trial window the replaced controller is kept as the fallback.
void ControlLoop::take_swap(double t_s, std::uint32_t& flags) noexcept {
  if (lifecycle() == LifecycleState::kFault) return;
  Controller* next = mailbox_->take_newest();
  if (next == nullptr) return;
  control::carry_over(*active_, *next);
  if (config_.trial_window_s > 0.0) {
    if (trial_previous_ == nullptr) trial_previous_ = active_;  // the last known-good one
    else retire_or_orphan(active_);                              // the one on trial is superseded
    trial_end_s_ = t_s + config_.trial_window_s;
    trial_baseline_m_ = std::fmax(envelope_m_, config_.trial_growth_floor_fraction * config_.touchdown_clearance_m);
    saturated_ticks_ = 0;
    trial_active_.store(true, std::memory_order_relaxed);
    trial_previous_id_.store(trial_previous_->id(), std::memory_order_relaxed);
  } else {
    retire_or_orphan(active_);
  }
  active_ = next;
  active_id_.store(active_->id(), std::memory_order_relaxed);
  bump(swaps_);
  flags |= kFlagSwapped;
}

void ControlLoop::check_watchdog(const TickTiming& timing, std::uint32_t& flags) noexcept {
  if (static_cast<int>(timing.consecutive_overruns) >= config_.watchdog_overruns) trip(FaultCause::kWatchdog, flags);
  const double T = config_.period_s();
  const auto missed = static_cast<double>(timing.missed_periods);
  if (config_.watchdog_max_gap_s > 0.0 && (missed + 1.0) * T > config_.watchdog_max_gap_s + 0.5 * T)
    trip(FaultCause::kWatchdog, flags);
  if (config_.watchdog_missed_fraction > 0.0) {
    // Missed periods, decaying with the window: ~ the count over the last window.
    watchdog_missed_ = watchdog_missed_ * std::exp(-(missed + 1.0) * T / config_.watchdog_window_s) + missed;
    if (watchdog_missed_ * T > config_.watchdog_missed_fraction * config_.watchdog_window_s)
      trip(FaultCause::kWatchdog, flags);
  }
}

// Sensors and interlocks, before the controller so a trip acts in this tick.
// Returns whether the measurement is usable.
bool ControlLoop::read_and_check(const TickTiming& timing, double t_s, std::uint32_t& flags) noexcept {
  const StepStatus read_status = io_->read_sensors(t_s, sensors_);
  bool sensors_valid = !control::is_error(read_status);
  for (int i = 0; i < kAxes && sensors_valid; ++i) {
    const auto k = static_cast<std::size_t>(i);
    sensors_valid = std::isfinite(sensors_.displacement_m[k]) && std::isfinite(sensors_.current_A[k]);
  }
  if (control::is_error(read_status)) flags |= kFlagIoError;
  if (!sensors_valid) {
    trip(FaultCause::kSensorFault, flags);
    levitating_ = false;  // nothing to control with: land on the touchdown bearings
    return false;
  }
  double max_x = 0.0, max_i = 0.0;
  for (int i = 0; i < kAxes; ++i) {
    const auto k = static_cast<std::size_t>(i);
    max_x = std::fmax(max_x, std::abs(sensors_.displacement_m[k]));
    max_i = std::fmax(max_i, std::abs(sensors_.current_A[k]));
  }
  envelope_m_ = std::fmax(max_x, envelope_m_ * envelope_decay_);
  if (max_i > config_.amplifier_limit_A) trip(FaultCause::kOverCurrent, flags);
  if (levitating_) {
    if (!armed_ && max_x < config_.liftoff_arm_fraction * config_.touchdown_clearance_m) armed_ = true;
    if (armed_ && max_x > config_.touchdown_clearance_m) trip(FaultCause::kTouchdown, flags);
    if (!armed_ && t_s > liftoff_deadline_s_) trip(FaultCause::kLiftoffTimeout, flags);
    check_watchdog(timing, flags);
  }
  return true;
}

// The trial window's watch: fall back before the interlocks would trip.
void ControlLoop::watch_trial(double t_s, std::uint32_t& flags) noexcept {
  if (trial_previous_ == nullptr) return;
  if (t_s >= trial_end_s_) {
    retire_or_orphan(trial_previous_);
    end_trial();
    return;
  }
  trial_remaining_s_.store(trial_end_s_ - t_s, std::memory_order_relaxed);
  flags |= kFlagTrial;
  if (!levitating_ || lifecycle() != LifecycleState::kLevitated) return;
  saturated_ticks_ = last_step_ == StepStatus::kSaturated ? saturated_ticks_ + 1 : 0;
  FallbackCause cause = FallbackCause::kNone;
  if (envelope_m_ > config_.trial_orbit_fraction * config_.touchdown_clearance_m) cause = FallbackCause::kOrbit;
  else if (envelope_m_ > config_.trial_growth_factor * trial_baseline_m_) cause = FallbackCause::kGrowth;
  else if (static_cast<double>(saturated_ticks_) * config_.period_s() >= config_.trial_saturation_s)
    cause = FallbackCause::kSaturation;
  if (cause == FallbackCause::kNone) return;
  Controller* previous = trial_previous_;
  control::carry_over(*active_, *previous);
  last_fallback_from_id_.store(active_->id(), std::memory_order_relaxed);
  retire_or_orphan(active_);
  active_ = previous;
  active_id_.store(active_->id(), std::memory_order_relaxed);
  end_trial();
  last_fallback_cause_.store(cause, std::memory_order_relaxed);
  bump(fallbacks_);
  flags |= kFlagFallback;
}

void ControlLoop::step_controller(std::uint32_t& flags) noexcept {
  if (!levitating_) {
    u_.setZero();
    last_step_ = StepStatus::kOk;
    return;
  }
  for (int i = 0; i < kAxes; ++i) y_[i] = sensors_.displacement_m[static_cast<std::size_t>(i)];
  StepStatus st = control::controller_step(*active_, y_, u_);
  if (control::is_error(st)) {
    trip(FaultCause::kControllerFault, flags);
    st = control::controller_step(*active_, y_, u_);  // the safe PID now
    if (control::is_error(st)) u_.setZero();
  }
  last_step_ = st;
  if (st == StepStatus::kSaturated) flags |= kFlagSaturated;
  flags |= kFlagLevitating;
}

double ControlLoop::add_excitation(std::int64_t tick) noexcept {
  double excitation = 0.0;
  if (levitating_ && lifecycle() == LifecycleState::kLevitated) {
    excitation = excitation_value(tick);
    if (excitation != 0.0) u_[cmd_.excitation.channel] += excitation;
  } else if (slot_in_use_.load(std::memory_order_relaxed) != -1) {
    slot_in_use_.store(-1, std::memory_order_release);
  }
  return excitation;
}

// Actuators. Speed goes to zero while a fault is latched or on an emergency
// stop, and follows the ramp during a stop.
void ControlLoop::write_actuators(double t_s, std::uint32_t& flags) noexcept {
  const bool fault = lifecycle() == LifecycleState::kFault;
  double speed = cmd_.speed_command_rad_s;
  if (fault || cmd_.stop == StopMode::kEmergency) speed = 0.0;
  else if (cmd_.stop == StopMode::kRamp) speed = std::fmin(speed, stop_ramp_rad_s_);
  applied_speed_rad_s_ = speed;
  for (int i = 0; i < kAxes; ++i) currents_.current_A[static_cast<std::size_t>(i)] = u_[i];
  currents_.speed_command_rad_s = speed;
  if (control::is_error(io_->write_currents(t_s, currents_))) {
    flags |= kFlagIoError;
    trip(FaultCause::kActuatorFault, flags);
  }
}

// Telemetry (drop + count when the daemon falls behind).
void ControlLoop::publish(const TickTiming& timing, double t_s, double excitation, std::uint32_t flags) noexcept {
  TelemetryFrame f;
  f.tick = static_cast<std::uint64_t>(timing.tick);
  f.t_s = t_s;
  f.speed_rad_s = sensors_.speed_rad_s;
  f.speed_command_rad_s = currents_.speed_command_rad_s;
  f.displacement_m = sensors_.displacement_m;
  f.monitored_m = sensors_.monitored_m;
  f.current_A = currents_.current_A;
  f.excitation_A = excitation;
  f.controller_id = active_->id();
  if (lifecycle() == LifecycleState::kFault) flags |= kFlagFault;
  if (armed_) flags |= kFlagArmed;
  if (cmd_.stop != StopMode::kNone) flags |= kFlagStopping;
  f.status_flags = flags;
  f.lifecycle = lifecycle();
  f.fault_cause = fault_cause_.load(std::memory_order_relaxed);
  telemetry_->push(f);
}

void ControlLoop::tick(const TickTiming& timing) noexcept {
  if (lifecycle() == LifecycleState::kUnconfigured) return;
  // Division, not * 1e-9: the quotient is correctly rounded, so t_s is the
  // double nearest to k T (e.g. exactly the literal 1.2344 for k T = 1.2344 s).
  const double t_s = static_cast<double>(timing.t_ns) / 1e9;
  std::uint32_t flags = timing.overran ? kFlagOverrun : 0u;
  bump(ticks_);
  for (auto*& o : orphans_)
    if (o != nullptr && mailbox_->retire(o)) o = nullptr;

  apply_command(t_s);
  take_swap(t_s, flags);
  if (read_and_check(timing, t_s, flags)) watch_trial(t_s, flags);
  step_controller(flags);
  const double excitation = add_excitation(timing.tick);
  write_actuators(t_s, flags);
  publish(timing, t_s, excitation, flags);
}

}  // namespace amb::loop
