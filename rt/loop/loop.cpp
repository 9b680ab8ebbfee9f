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

RigLoop::~RigLoop() {
  // The loop is stopped: whatever it still holds is freed here, off the RT path.
  if (active_ != nullptr && active_ != safe_.get()) delete active_;
  delete orphan_;
}

void RigLoop::configure(const LoopConfig& config, IoBackend& io, std::unique_ptr<Controller> safe_pid) {
  if (lifecycle() == LifecycleState::kLevitated || lifecycle() == LifecycleState::kFault)
    throw ConfigError("", "configure() only when not levitated and not faulted");
  if (config.period_ns <= 0) throw ConfigError("/period_ns", "must be > 0");
  if (!(config.touchdown_clearance_m > 0.0)) throw ConfigError("/touchdown_clearance_m", "must be > 0");
  if (!(config.amplifier_limit_A > 0.0)) throw ConfigError("/amplifier_limit_A", "must be > 0");
  if (config.watchdog_overruns < 1) throw ConfigError("/watchdog_overruns", "must be >= 1");
  if (!(config.liftoff_arm_fraction > 0.0 && config.liftoff_arm_fraction <= 1.0))
    throw ConfigError("/liftoff_arm_fraction", "must be in (0, 1]");
  if (!(config.liftoff_timeout_s > 0.0)) throw ConfigError("/liftoff_timeout_s", "must be > 0");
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
  io_ = &io;
  safe_ = std::move(safe_pid);
  active_ = safe_.get();
  mailbox_ = std::move(mailbox);
  telemetry_ = std::move(telemetry);
  cmd_ = LoopCommand{};
  clear_seen_ = 0;
  levitating_ = false;
  armed_ = false;
  active_id_.store(active_->id(), std::memory_order_relaxed);
  fault_cause_.store(FaultCause::kNone, std::memory_order_relaxed);
  fault_bits_.store(0, std::memory_order_relaxed);
  set_lifecycle(LifecycleState::kConfigured);
}

std::span<double> RigLoop::excitation_table(int slot) noexcept {
  if (slot < 0 || slot > 1) return {};
  return {excitation_tables_[static_cast<std::size_t>(slot)]};
}

double RigLoop::excitation_value(std::int64_t k) noexcept {
  const Excitation& e = cmd_.excitation;
  int slot = -1;
  double v = 0.0;
  if (e.kind != Excitation::Kind::kOff && e.channel >= 0 && e.channel < kAxes && k >= e.start_tick &&
      k < e.end_tick && std::isfinite(e.amplitude_A)) {
    const auto n = k - e.start_tick;
    if (e.kind == Excitation::Kind::kSine && std::isfinite(e.frequency_hz) && std::isfinite(e.phase_rad)) {
      // Phase from the integer tick count: no accumulated rounding over a record.
      const double cycles = e.frequency_hz * (static_cast<double>(n) * config_.period_s());
      v = e.amplitude_A * std::sin(2.0 * 3.14159265358979323846 * (cycles - std::floor(cycles)) + e.phase_rad);
    } else if (e.kind == Excitation::Kind::kTable && (e.table_slot == 0 || e.table_slot == 1) && e.table_length > 0 &&
               static_cast<std::size_t>(e.table_length) <= excitation_tables_[static_cast<std::size_t>(e.table_slot)].size()) {
      slot = e.table_slot;
      v = e.amplitude_A * excitation_tables_[static_cast<std::size_t>(slot)][static_cast<std::size_t>(n % e.table_length)];
    }
  }
  if (slot_in_use_.load(std::memory_order_relaxed) != slot) slot_in_use_.store(slot, std::memory_order_release);
  return v;
}

void RigLoop::validate_controller(const Controller& c) const {
  const double T = config_.period_s();
  if (std::abs(c.params.ts_s - T) > 1e-9 * T)
    throw ConfigError("/ts_s", "controller sample time " + std::to_string(c.params.ts_s) + " s differs from the loop period " +
                                   std::to_string(T) + " s");
  const auto& l = c.params.parts.limits;
  for (int i = 0; i < kAxes; ++i)
    if (l.u_min_A[i] < -config_.amplifier_limit_A || l.u_max_A[i] > config_.amplifier_limit_A)
      throw ConfigError("/limits/" + std::to_string(i), "command limits exceed the amplifier limit");
}

bool RigLoop::offer_controller(std::unique_ptr<Controller> c) {
  if (!mailbox_) throw ConfigError("", "loop not configured");
  if (!c) throw ConfigError("", "null controller");
  validate_controller(*c);
  return mailbox_->offer(std::move(c));
}

LoopStatus RigLoop::status() const noexcept {
  LoopStatus s;
  s.lifecycle = lifecycle();
  s.fault_cause = fault_cause_.load(std::memory_order_relaxed);
  s.fault_bits = fault_bits_.load(std::memory_order_relaxed);
  s.active_controller_id = active_id_.load(std::memory_order_relaxed);
  s.ticks = ticks_.load(std::memory_order_relaxed);
  s.swaps = swaps_.load(std::memory_order_relaxed);
  s.trips = trips_.load(std::memory_order_relaxed);
  s.telemetry_dropped = telemetry_ ? telemetry_->dropped() : 0;
  return s;
}

void RigLoop::trip(FaultCause cause, std::uint32_t& flags) noexcept {
  fault_bits_.store(fault_bits_.load(std::memory_order_relaxed) | fault_bit(cause), std::memory_order_relaxed);
  if (lifecycle() == LifecycleState::kFault) return;  // already latched: keep the first cause
  fault_cause_.store(cause, std::memory_order_relaxed);
  set_lifecycle(LifecycleState::kFault);
  bump(trips_);
  flags |= kFlagTripped;
  if (active_ != safe_.get()) {
    control::carry_over(*active_, *safe_);
    if (!mailbox_->retire(active_)) orphan_ = active_;
    active_ = safe_.get();
    active_id_.store(active_->id(), std::memory_order_relaxed);
  }
}

void RigLoop::tick(const TickTiming& timing) noexcept {
  if (lifecycle() == LifecycleState::kUnconfigured) return;
  // Division, not * 1e-9: the quotient is correctly rounded, so t_s is the
  // double nearest to k T (e.g. exactly the literal 1.2344 for k T = 1.2344 s).
  const double t_s = static_cast<double>(timing.t_ns) / 1e9;
  std::uint32_t flags = timing.overran ? kFlagOverrun : 0u;
  bump(ticks_);

  if (orphan_ != nullptr && mailbox_->retire(orphan_)) orphan_ = nullptr;

  // 1. Commands and lifecycle transitions.
  if (commands_.take()) cmd_ = commands_.front();
  if (cmd_.clear_fault_request != clear_seen_) {
    clear_seen_ = cmd_.clear_fault_request;
    if (lifecycle() == LifecycleState::kFault) {
      fault_cause_.store(FaultCause::kNone, std::memory_order_relaxed);
      fault_bits_.store(0, std::memory_order_relaxed);
      set_lifecycle(levitating_ && cmd_.levitate ? LifecycleState::kLevitated : LifecycleState::kConfigured);
      if (lifecycle() == LifecycleState::kConfigured) levitating_ = false;
    }
  }
  if (lifecycle() == LifecycleState::kConfigured && cmd_.levitate) {
    // Lift-off: start the active controller from a clean state.
    active_->state.parts.pid = control::PidState{};
    active_->state.parts.ss.reset();
    levitating_ = true;
    armed_ = false;
    liftoff_deadline_s_ = t_s + config_.liftoff_timeout_s;
    set_lifecycle(LifecycleState::kLevitated);
  } else if (lifecycle() == LifecycleState::kLevitated && !cmd_.levitate) {
    levitating_ = false;
    set_lifecycle(LifecycleState::kConfigured);
  }

  // 2. Controller swap at the tick boundary (never while a fault is latched).
  if (lifecycle() != LifecycleState::kFault) {
    if (Controller* next = mailbox_->take_newest()) {
      control::carry_over(*active_, *next);
      if (active_ != safe_.get() && !mailbox_->retire(active_)) orphan_ = active_;
      active_ = next;
      active_id_.store(active_->id(), std::memory_order_relaxed);
      bump(swaps_);
      flags |= kFlagSwapped;
    }
  }

  // 3. Sensors.
  const StepStatus read_status = io_->read_sensors(t_s, sensors_);
  bool sensors_valid = !control::is_error(read_status);
  for (int i = 0; i < kAxes && sensors_valid; ++i) {
    const auto k = static_cast<std::size_t>(i);
    sensors_valid = std::isfinite(sensors_.displacement_m[k]) && std::isfinite(sensors_.current_A[k]);
  }
  if (control::is_error(read_status)) flags |= kFlagIoError;

  // 4. Interlocks, before the controller so a trip acts in this tick.
  if (!sensors_valid) {
    trip(FaultCause::kSensorFault, flags);
    levitating_ = false;  // nothing to control with: land on the touchdown bearings
  } else {
    double max_x = 0.0, max_i = 0.0;
    for (int i = 0; i < kAxes; ++i) {
      const auto k = static_cast<std::size_t>(i);
      max_x = std::fmax(max_x, std::abs(sensors_.displacement_m[k]));
      max_i = std::fmax(max_i, std::abs(sensors_.current_A[k]));
    }
    if (max_i > config_.amplifier_limit_A) trip(FaultCause::kOverCurrent, flags);
    if (levitating_) {
      if (!armed_ && max_x < config_.liftoff_arm_fraction * config_.touchdown_clearance_m) armed_ = true;
      if (armed_ && max_x > config_.touchdown_clearance_m) trip(FaultCause::kTouchdown, flags);
      if (!armed_ && t_s > liftoff_deadline_s_) trip(FaultCause::kLiftoffTimeout, flags);
      if (static_cast<int>(timing.consecutive_overruns) >= config_.watchdog_overruns) trip(FaultCause::kWatchdog, flags);
    }
  }

  // 5. Controller.
  if (levitating_) {
    for (int i = 0; i < kAxes; ++i) y_[i] = sensors_.displacement_m[static_cast<std::size_t>(i)];
    StepStatus st = control::controller_step(*active_, y_, u_);
    if (control::is_error(st)) {
      trip(FaultCause::kControllerFault, flags);
      st = control::controller_step(*active_, y_, u_);  // the safe PID now
      if (control::is_error(st)) u_.setZero();
    }
    if (st == StepStatus::kSaturated) flags |= kFlagSaturated;
    flags |= kFlagLevitating;
  } else {
    u_.setZero();
  }
  double excitation = 0.0;
  if (levitating_ && lifecycle() == LifecycleState::kLevitated) {
    excitation = excitation_value(timing.tick);
    if (excitation != 0.0) u_[cmd_.excitation.channel] += excitation;
  } else if (slot_in_use_.load(std::memory_order_relaxed) != -1) {
    slot_in_use_.store(-1, std::memory_order_release);
  }

  // 6. Actuators. Speed goes to zero while a fault is latched.
  const bool fault = lifecycle() == LifecycleState::kFault;
  for (int i = 0; i < kAxes; ++i) currents_.current_A[static_cast<std::size_t>(i)] = u_[i];
  currents_.speed_command_rad_s = fault ? 0.0 : cmd_.speed_command_rad_s;
  if (control::is_error(io_->write_currents(t_s, currents_))) {
    flags |= kFlagIoError;
    trip(FaultCause::kActuatorFault, flags);
  }

  // 7. Telemetry (drop + count when the daemon falls behind).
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
  f.status_flags = flags;
  f.lifecycle = lifecycle();
  f.fault_cause = fault_cause_.load(std::memory_order_relaxed);
  telemetry_->push(f);
}

}  // namespace amb::loop
