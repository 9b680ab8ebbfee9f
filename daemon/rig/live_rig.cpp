#include "daemon/rig/live_rig.hpp"

#include <chrono>
#include <cmath>
#include <vector>

#include "rt/core/error.hpp"
#include "numerics/design/rotor/rotor_plant.hpp"
#include "rt/io/sim_backend.hpp"
#include "rt/io/udp_backend.hpp"
#include "numerics/model/fem.hpp"
#include "app/codec/campaign_commands.hpp"
#include "app/codec/model_commands.hpp"
#include "app/codec/rig_command.hpp"
#include "app/codec/schema.hpp"

namespace amb::daemon {

using nlohmann::json;

namespace {

json histogram_json(const loop::LatencyHistogram& h) {
  return {{"p50", h.percentile(0.5)}, {"p99", h.percentile(0.99)}, {"max", h.max()}};
}

json policy_json(const loop::RtPolicyReport& p) {
  return {{"policy", p.policy},           {"priority", p.priority},     {"cpu", p.cpu},
          {"memory_locked", p.memory_locked}, {"summary", p.summary()}, {"sched_error", p.sched_error},
          {"mlock_error", p.mlock_error}};
}
}  // namespace

LiveRig::LiveRig(LiveRigOptions options, StreamHub& hub) : options_(std::move(options)), hub_(hub) {
  const auto l = design::rotor::paper_rig_loop();
  if (options_.io == "udp") {
    if (options_.peer_port <= 0 || options_.peer_port > 65535) throw ConfigError("/peer_port", "required with io = udp");
    io::UdpBackendConfig uc;
    uc.peer_address = options_.peer_address;
    uc.peer_port = static_cast<std::uint16_t>(options_.peer_port);
    uc.period_ns = static_cast<std::int64_t>(std::llround(l.ts_s * 1e9));
    backend_ = std::make_unique<io::UdpBackend>(uc);
    pacing_ = loop::Pacing::kDeadline;
  } else if (options_.io == "sim") {
    const model::RotorDescription rotor = codec::request_rotor(json{{"preset", "paper-rig"}});
    codec::validate_schema("frf_request", json{{"rig", options_.sim_rig}}, "/sim_rig");
    io::SimBackendConfig sc = codec::request_sim_rig(json{{"preset", "paper-rig"}, {"rig", options_.sim_rig}}).backend;
    if (options_.unbalance_kg_m > 0) {
      const auto m = model::assemble(rotor);
      sc.plant.unbalance.push_back({m.disk_nodes.front(), options_.unbalance_kg_m, 0.0});
    }
    sc.touchdown_gap_m = options_.touchdown_gap_m;
    backend_ = std::make_unique<io::SimBackend>(sc);
    pacing_ = loop::Pacing::kSimulated;
  } else {
    throw ConfigError("/io", "sim or udp");
  }
}

LiveRig::~LiveRig() { stop(); }

void LiveRig::start(const design::rotor::Controller& safe_controller, std::uint32_t safe_id,
                    const std::string& safe_name) {
  loop::LoopConfig lc;
  lc.period_ns = static_cast<std::int64_t>(std::llround(design::rotor::paper_rig_loop().ts_s * 1e9));
  lc.watchdog_overruns = options_.watchdog_overruns;
  lc.excitation_table_capacity = 16384;  // multisine periods for live FRF campaigns
  lc.trial_window_s = options_.trial_window_s;
  lc.trial_orbit_fraction = options_.trial_orbit_fraction;
  lc.trial_growth_factor = options_.trial_growth_factor;
  lc.stop_decel_rad_s2 = rpm_to_rad_s(options_.stop_decel_rpm_s);
  if (pacing_ == loop::Pacing::kDeadline) {
    lc.watchdog_max_gap_s = options_.watchdog_max_gap_s;
    lc.watchdog_missed_fraction = options_.watchdog_missed_fraction;
  }
  loop_.configure(lc, *backend_, design::rotor::rt_controller(design::rotor::pid_part(safe_controller), safe_id));
  safe_id_ = safe_id;
  {
    std::lock_guard lock(mutex_);
    names_[safe_id] = safe_name;
    cmd_.levitate = options_.levitate_at_start;
    loop_.command(cmd_);
  }
  started_ = true;
  loop_thread_ = std::thread([this, period = lc.period_ns] {
    const auto report = loop::apply_rt_policy(options_.policy);
    {
      std::lock_guard lock(mutex_);
      policy_ = report;
      policy_ready_ = true;
    }
    loop::MonotonicClock clock;
    loop::run_loop(clock, loop_, period, INT64_MAX / 4, stats_, &stop_, 0, pacing_);
  });
  consumer_thread_ = std::thread([this] { consume(); });
}

void LiveRig::stop() {
  if (!started_.exchange(false)) return;
  stop_ = true;
  if (loop_thread_.joinable()) loop_thread_.join();
  if (consumer_thread_.joinable()) consumer_thread_.join();
  loop_.collect_retired();
}

void LiveRig::consume() {
  std::vector<loop::TelemetryFrame> buf(2048);
  auto last_state = std::chrono::steady_clock::now() - std::chrono::seconds(1);
  while (!stop_.load(std::memory_order_relaxed)) {
    std::size_t total = 0;
    while (std::size_t n = loop_.telemetry().pop_bulk(buf.data(), buf.size())) {
      {
        std::lock_guard tap_lock(tap_mutex_);
        if (tap_)
          for (std::size_t i = 0; i < n; ++i) tap_->push(buf[i]);
      }
      hub_.publish_frames(buf.data(), n);
      note_frames(buf.data(), n);
      speed_rad_s_.store(buf[n - 1].speed_rad_s, std::memory_order_relaxed);
      total += n;
      if (total > 100000) break;  // let the state check below run under a flood
    }
    const auto now = std::chrono::steady_clock::now();
    if (now - last_state > std::chrono::milliseconds(50)) {
      last_state = now;
      {
        std::lock_guard lock(mutex_);
        loop_.collect_retired();
      }
      note_counters();
      update_realtime_factor();
      publish_state_if_changed(false);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

void LiveRig::publish_state_if_changed(bool force) {
  json s = state();
  // What changes on its own every tick (counters, speed) does not make an event.
  json key = {s["lifecycle"], s["fault"], s["active_controller"], s["speed_command_rpm"], s.value("run_id", json())};
  if (!force && key == last_published_) return;
  last_published_ = key;
  hub_.publish_event({{"type", "rig_state"}, {"state", std::move(s)}});
}

void LiveRig::set_tap(std::shared_ptr<bridge::SpscRing<loop::TelemetryFrame>> tap) {
  std::lock_guard lock(tap_mutex_);
  tap_ = std::move(tap);
}

void LiveRig::campaign_command(double speed_command_rad_s, const loop::Excitation& excitation) {
  std::lock_guard lock(mutex_);
  cmd_.speed_command_rad_s = speed_command_rad_s;
  cmd_.excitation = excitation;
  loop_.command(cmd_);
}

loop::LoopCommand LiveRig::command() const {
  std::lock_guard lock(mutex_);
  return cmd_;
}

void LiveRig::levitate() {
  {
    std::lock_guard lock(mutex_);
    cmd_.levitate = true;
    cmd_.stop = loop::StopMode::kNone;
    loop_.command(cmd_);
  }
  record("command", "info", "levitate", json::object());
}

void LiveRig::stop_rotor() {
  {
    std::lock_guard lock(mutex_);
    cmd_.stop = loop::StopMode::kRamp;
    cmd_.speed_command_rad_s = 0.0;
    cmd_.excitation = loop::Excitation{};
    loop_.command(cmd_);
  }
  record("command", "info", "stop", {{"decel_rpm_s", options_.stop_decel_rpm_s}});
}

void LiveRig::emergency_stop() {
  {
    std::lock_guard lock(mutex_);
    cmd_.stop = loop::StopMode::kEmergency;
    cmd_.levitate = false;
    cmd_.speed_command_rad_s = 0.0;
    cmd_.excitation = loop::Excitation{};
    loop_.command(cmd_);
  }
  record("command", "warning", "emergency_stop", json::object());
}

void LiveRig::set_speed_rpm(double rpm) {
  {
    std::lock_guard lock(mutex_);
    cmd_.speed_command_rad_s = rpm_to_rad_s(rpm);
    loop_.command(cmd_);
  }
  record("command", "info", "speed", {{"speed_command_rpm", rpm}});
}

void LiveRig::clear_fault() {
  const auto st = loop_.status();
  {
    std::lock_guard lock(mutex_);
    ++cmd_.clear_fault_request;
    loop_.command(cmd_);
  }
  if (events_ != nullptr) events_->clear_alarm();
  record("command", "info", "clear_fault", {{"fault", loop::to_string(st.fault_cause)}});
}

void LiveRig::offer(const design::rotor::Controller& controller, std::uint32_t id, const std::string& name) {
  // Built and validated before the lock: the handlers that read the rig state
  // take the same mutex and must not wait behind the allocation.
  auto c = design::rotor::rt_controller(controller, id);
  loop_.validate_controller(*c);
  std::lock_guard lock(mutex_);  // one producer at a time for the loop's mailbox
  names_[id] = name;
  loop_.offer_controller(std::move(c));
}

double LiveRig::speed_rpm() const noexcept { return rad_s_to_rpm(speed_rad_s_.load(std::memory_order_relaxed)); }

std::pair<double, double> LiveRig::timing_p999_s() const noexcept {
  return {static_cast<double>(stats_.wake_latency_ns.percentile(0.999)) * 1e-9,
          static_cast<double>(stats_.compute_ns.percentile(0.999)) * 1e-9};
}

std::string LiveRig::controller_name(std::uint32_t id) const {
  std::lock_guard lock(mutex_);
  auto it = names_.find(id);
  return it == names_.end() ? std::string() : it->second;
}

void LiveRig::record(const std::string& kind, const std::string& severity, const std::string& cause, json detail,
                     std::optional<std::uint32_t> controller_id) {
  if (events_ == nullptr) return;
  const std::uint32_t id = controller_id.value_or(loop_.status().active_controller_id);
  Store::RigEvent e;
  e.kind = kind;
  e.severity = severity;
  e.cause = cause;
  e.speed_rpm = speed_rpm();
  e.controller_id = id;
  e.controller = controller_name(id);
  e.detail = std::move(detail);
  events_->record(std::move(e));
}

// Consumer thread: the loop marks trips, swaps and fallbacks in the frame of
// the tick they happened in; each becomes an event with that tick's speed.
void LiveRig::note_frames(const loop::TelemetryFrame* frames, std::size_t n) {
  constexpr std::uint32_t kMarks = loop::kFlagTripped | loop::kFlagSwapped | loop::kFlagFallback;
  for (std::size_t i = 0; i < n; ++i) {
    const auto& f = frames[i];
    if ((f.status_flags & kMarks) == 0) continue;
    speed_rad_s_.store(f.speed_rad_s, std::memory_order_relaxed);
    const json at = {{"tick", f.tick}, {"t_s", f.t_s}};
    if (f.status_flags & loop::kFlagFallback) {
      const auto st = loop_.status();
      json d = at;
      d["from_controller_id"] = st.last_fallback_from_id;
      d["from_controller"] = controller_name(st.last_fallback_from_id);
      record("fallback", "alarm", loop::to_string(st.last_fallback_cause), d, f.controller_id);
      ++seen_fallbacks_;
    }
    if (f.status_flags & loop::kFlagTripped) {
      record("trip", "alarm", loop::to_string(f.fault_cause), at, f.controller_id);
      ++seen_trips_;
    }
    if ((f.status_flags & loop::kFlagSwapped) && !(f.status_flags & loop::kFlagFallback)) {
      record("swap", "info", "activated", at, f.controller_id);
      ++seen_swaps_;
    }
  }
}

// Frames the ring dropped may have carried a mark: the counters catch those.
void LiveRig::note_counters() {
  const auto st = loop_.status();
  if (st.trips > seen_trips_) {
    record("trip", "alarm", loop::to_string(st.fault_cause), {{"from_counters", true}});
    seen_trips_ = st.trips;
  }
  if (st.fallbacks > seen_fallbacks_) {
    record("fallback", "alarm", loop::to_string(st.last_fallback_cause), {{"from_counters", true}});
    seen_fallbacks_ = st.fallbacks;
  }
  if (st.swaps > seen_swaps_ + seen_fallbacks_) seen_swaps_ = st.swaps - seen_fallbacks_;
}

void LiveRig::update_realtime_factor() {
  const auto now = std::chrono::steady_clock::now();
  if (now - rtf_at_ < std::chrono::seconds(1)) return;
  const std::uint64_t ticks = stats_.ticks.load(std::memory_order_relaxed);
  const std::int64_t lag = stats_.lag_ns.load(std::memory_order_relaxed);
  if (rtf_at_ != std::chrono::steady_clock::time_point{} && ticks > rtf_ticks_) {
    const double rig_s = static_cast<double>(ticks - rtf_ticks_) * loop_.config().period_s();
    const double wall_s = std::chrono::duration<double>(now - rtf_at_).count();
    realtime_factor_.store(pacing_ == loop::Pacing::kSimulated ? rig_s / wall_s : 1.0, std::memory_order_relaxed);
  }
  rtf_ticks_ = ticks;
  rtf_lag_ns_ = lag;
  rtf_at_ = now;
}

std::string LiveRig::lifecycle() const { return loop::to_string(loop_.status().lifecycle); }

json LiveRig::policy() const {
  std::lock_guard lock(mutex_);
  return policy_ready_ ? policy_json(policy_) : json{{"policy", "pending"}};
}

void LiveRig::set_owner(std::optional<std::int64_t> run_id) {
  {
    std::lock_guard lock(mutex_);
    owner_ = run_id;
  }
}

std::optional<std::int64_t> LiveRig::owner() const {
  std::lock_guard lock(mutex_);
  return owner_;
}

json LiveRig::state() const {
  const auto st = loop_.status();
  json faults = json::array();
  for (int c = 1; c <= static_cast<int>(loop::FaultCause::kLiftoffTimeout); ++c) {
    const auto cause = static_cast<loop::FaultCause>(c);
    if (st.fault_bits & loop::fault_bit(cause)) faults.push_back(loop::to_string(cause));
  }
  json s;
  s["lifecycle"] = loop::to_string(st.lifecycle);
  s["fault"] = loop::to_string(st.fault_cause);
  s["faults"] = faults;
  s["speed_rpm"] = rad_s_to_rpm(speed_rad_s_.load(std::memory_order_relaxed));
  s["backend"] = options_.io;
  s["telemetry_dropped"] = st.telemetry_dropped;
  s["swaps"] = st.swaps;
  s["trips"] = st.trips;
  s["fallbacks"] = st.fallbacks;
  s["stop"] = loop::to_string(st.stop);
  s["trial"] = {{"active", st.trial_active},
                {"remaining_s", st.trial_remaining_s},
                {"previous_controller_id", st.trial_active ? json(st.trial_previous_id) : json(nullptr)}};
  s["alarm"] = events_ != nullptr ? events_->alarm() : json(nullptr);
  s["alarm_cleared_through"] = events_ != nullptr ? events_->alarm_cleared_through() : 0;
  {
    std::lock_guard lock(mutex_);
    s["speed_command_rpm"] = rad_s_to_rpm(cmd_.speed_command_rad_s);
    s["levitate_command"] = cmd_.levitate;
    auto it = names_.find(st.active_controller_id);
    s["active_controller"] = {{"id", st.active_controller_id},
                              {"name", it == names_.end() ? std::string() : it->second}};
    if (owner_) s["run_id"] = *owner_;
    s["rt"] = {{"ticks", stats_.ticks.load()},
               {"overruns", stats_.overruns.load()},
               {"missed_periods", stats_.missed_periods.load()},
               {"max_consecutive_overruns", stats_.max_consecutive_overruns.load()},
               {"pacing", pacing_ == loop::Pacing::kSimulated ? "simulated" : "deadline"},
               {"realtime_factor", realtime_factor_.load(std::memory_order_relaxed)},
               {"behind_wall_clock_s", static_cast<double>(stats_.lag_ns.load()) * 1e-9},
               {"late_ticks", stats_.late_ticks.load()},
               {"wake_latency_ns", histogram_json(stats_.wake_latency_ns)},
               {"compute_ns", histogram_json(stats_.compute_ns)},
               {"policy", policy_ready_ ? policy_json(policy_) : json{{"policy", "pending"}}}};
  }
  return s;
}

}  // namespace amb::daemon
