#include "numerics/campaign/batch_session.hpp"

#include <algorithm>
#include <string>

#include "rt/core/error.hpp"

namespace amb::campaign {

bool BatchSession::supports(const SimRig& rig, std::string* why) { return io::SimBatch::supports(rig.backend, why); }

BatchSession::BatchSession(const SimRig& rig, int lanes, plant::KernelIsa isa) : rig_(rig) {
  if (!rig_.safe_controller) throw ConfigError("/controller", "a safe PID controller is required");
  rig_.loop.telemetry_capacity = 2048;  // as RigSession: drained after every half-ring chunk
  batch_ = std::make_unique<io::SimBatch>(rig_.backend, lanes, isa);
  buffer_.resize(rig_.loop.telemetry_capacity);
  commands_.resize(static_cast<size_t>(lanes));
  std::vector<std::uint64_t> seeds(static_cast<size_t>(lanes), rig_.backend.chain.noise_seed);
  restart(seeds);
}

void BatchSession::restart(std::span<const std::uint64_t> seeds) {
  batch_->reset(seeds);
  start_loops();
}

// As RigSession::start_loop, per lane: a fresh loop, its controllers, levitate.
void BatchSession::start_loops() {
  loops_.clear();
  for (int b = 0; b < batch_->lanes(); ++b) {
    auto l = std::make_unique<loop::ControlLoop>();
    l->configure(rig_.loop, batch_->lane(b), rig_.safe_controller());
    if (rig_.controller && !l->offer_controller(rig_.controller()))
      throw ConfigError("/controller", "the loop did not take the controller");
    loops_.push_back(std::move(l));
    loop::LoopCommand c;
    c.levitate = true;
    command(b, c);
  }
  next_tick_ = 0;
}

void BatchSession::command(int lane, const loop::LoopCommand& c) {
  loops_[static_cast<size_t>(lane)]->command(c);
  commands_[static_cast<size_t>(lane)] = c;
}

void BatchSession::run(std::int64_t n_ticks, const std::function<void(int, const loop::TelemetryFrame&)>& sink) {
  const auto chunk_max = static_cast<std::int64_t>(rig_.loop.telemetry_capacity / 2);
  const std::int64_t period_ns = rig_.loop.period_ns;
  while (n_ticks > 0) {
    const std::int64_t chunk = std::min(n_ticks, chunk_max);
    bool lockstep = true;
    for (std::int64_t i = 0; i < chunk && lockstep; ++i) {
      const std::int64_t k = next_tick_ + i;
      const loop::TickTiming timing{k, k * period_ns, 0, false, 0};
      for (auto& l : loops_) l->tick(timing);
      lockstep = batch_->advance() == loop::StepStatus::kOk;
    }
    next_tick_ += chunk;
    n_ticks -= chunk;
    for (int b = 0; b < batch_->lanes(); ++b) {
      auto& ring = loops_[static_cast<size_t>(b)]->telemetry();
      while (const std::size_t n = ring.pop_bulk(buffer_.data(), buffer_.size()))
        for (std::size_t j = 0; j < n; ++j) sink(b, buffer_[j]);
    }
    for (int b = 0; b < batch_->lanes(); ++b) {
      const auto st = loops_[static_cast<size_t>(b)]->status();
      if (st.lifecycle == loop::LifecycleState::kFault)
        throw RigFault("the rig of lane " + std::to_string(b) + " faulted (" + loop::to_string(st.fault_cause) +
                       ") by tick " + std::to_string(next_tick_) + " (t = " +
                       std::to_string(static_cast<double>(next_tick_) * rig_.loop.period_s()) + " s)");
    }
    if (!lockstep) throw RigFault("the batched rig lost lockstep (a lane commanded a speed change)");
  }
}

}  // namespace amb::campaign
