#include "numerics/campaign/rig_session.hpp"

#include <algorithm>
#include <string>

#include "rt/core/error.hpp"

namespace amb::campaign {

RigSession::RigSession(const SimRig& rig) : rig_(rig) {
  if (!rig_.safe_controller) throw ConfigError("/controller", "a safe PID controller is required");
  // Chunks of half the ring: a chunk never overflows it. The ring is drained
  // on this thread after every chunk, so 2048 frames suffice; a small ring is
  // cheap to allocate anew at every restart (a campaign point).
  rig_.loop.telemetry_capacity = 2048;
  backend_ = std::make_unique<io::SimBackend>(rig_.backend);
  buffer_.resize(rig_.loop.telemetry_capacity);
  start_loop();
}

void RigSession::restart(std::uint64_t noise_seed) {
  backend_->reset(noise_seed);
  start_loop();
}

void RigSession::start_loop() {
  loop_ = std::make_unique<loop::ControlLoop>();
  loop_->configure(rig_.loop, *backend_, rig_.safe_controller());
  if (rig_.controller && !loop_->offer_controller(rig_.controller()))
    throw ConfigError("/controller", "the loop did not take the controller");
  next_tick_ = 0;
  clock_ = loop::VirtualClock{};
  loop::LoopCommand c;
  c.levitate = true;
  command(c);
}

void RigSession::run(std::int64_t n_ticks, const std::function<void(const loop::TelemetryFrame&)>& sink) {
  const auto chunk_max = static_cast<std::int64_t>(rig_.loop.telemetry_capacity / 2);
  auto& ring = loop_->telemetry();
  while (n_ticks > 0) {
    const std::int64_t chunk = std::min(n_ticks, chunk_max);
    const auto s = loop::run_loop(clock_, *loop_, rig_.loop.period_ns, chunk, stats_, nullptr, next_tick_);
    next_tick_ += s.ticks_scheduled;
    n_ticks -= s.ticks_scheduled;
    while (const std::size_t n = ring.pop_bulk(buffer_.data(), buffer_.size()))
      for (std::size_t i = 0; i < n; ++i) sink(buffer_[i]);
    const auto st = loop_->status();
    if (st.lifecycle == loop::LifecycleState::kFault)
      throw RigFault(std::string("the rig faulted (") + loop::to_string(st.fault_cause) + ") at tick " +
                     std::to_string(next_tick_) + " (t = " +
                     std::to_string(static_cast<double>(next_tick_) * rig_.loop.period_s()) + " s)");
  }
}

}  // namespace amb::campaign
