#include "daemon/stream/hub.hpp"

#include "rt/core/units.hpp"

#include <cmath>

namespace amb::daemon {

using nlohmann::json;

void fold_sample(TelemetrySample& acc, const TelemetrySample& s) noexcept {
  // per plane the whole (x, y) of largest radius: x and y of one instant, so an orbit stays on itself
  for (std::size_t i = 0; i + 1 < acc.monitored_m.size(); i += 2) {
    const double r2 = s.monitored_m[i] * s.monitored_m[i] + s.monitored_m[i + 1] * s.monitored_m[i + 1];
    const double a2 = acc.monitored_m[i] * acc.monitored_m[i] + acc.monitored_m[i + 1] * acc.monitored_m[i + 1];
    if (r2 > a2) {
      acc.monitored_m[i] = s.monitored_m[i];
      acc.monitored_m[i + 1] = s.monitored_m[i + 1];
    }
  }
  for (std::size_t i = 0; i < acc.current_A.size(); ++i)
    if (std::abs(s.current_A[i]) > std::abs(acc.current_A[i])) acc.current_A[i] = s.current_A[i];
  acc.t_s = s.t_s;
  acc.speed_rad_s = s.speed_rad_s;
  acc.lifecycle = s.lifecycle;
  acc.frames += s.frames;
}

bool Decimator::add(const TelemetrySample& s, TelemetrySample& out) noexcept {
  if (rate_hz_ <= 0.0) return false;
  const double width = 1.0 / rate_hz_;
  if (!open_) {
    acc_ = s;
    open_ = true;
    bucket_end_s_ = std::floor(s.t_s / width) * width + width;
  } else {
    fold_sample(acc_, s);
  }
  // A sample at or past the bucket's end closes it (the sample belongs to it:
  // a sample is the fold of the time up to its t_s).
  if (s.t_s + 1e-12 >= bucket_end_s_) {
    out = acc_;
    open_ = false;
    return true;
  }
  return false;
}

void StreamHub::add(const std::shared_ptr<StreamSink>& sink) {
  std::lock_guard lock(mutex_);
  sinks_.push_back(sink);
}

std::vector<std::shared_ptr<StreamSink>> StreamHub::live_sinks() {
  std::vector<std::shared_ptr<StreamSink>> out;
  std::lock_guard lock(mutex_);
  out.reserve(sinks_.size());
  std::size_t kept = 0;
  for (auto& w : sinks_) {
    if (auto s = w.lock()) {
      out.push_back(std::move(s));
      sinks_[kept++] = w;
    }
  }
  sinks_.resize(kept);
  return out;
}

std::size_t StreamHub::subscriber_count() { return live_sinks().size(); }

void StreamHub::publish_frames(const loop::TelemetryFrame* frames, std::size_t n) {
  if (n == 0) return;
  if (!base_init_) {
    base_.set_rate(kBaseRateHz);
    base_init_ = true;
  }
  scratch_ = live_sinks();
  for (std::size_t i = 0; i < n; ++i) {
    const auto& f = frames[i];
    TelemetrySample s;
    s.t_s = f.t_s;
    s.speed_rad_s = f.speed_rad_s;
    for (std::size_t c = 0; c < 6; ++c) s.monitored_m[c] = f.monitored_m[c];
    for (std::size_t c = 0; c < 4; ++c) s.current_A[c] = f.current_A[c];
    s.lifecycle = f.lifecycle;
    s.frames = 1;
    TelemetrySample base;
    if (base_.add(s, base)) deliver(base);
  }
  scratch_.clear();  // drop our references outside the lock
}

void StreamHub::deliver(const TelemetrySample& base) {
  base_samples_.fetch_add(1, std::memory_order_relaxed);
  for (auto& sink : scratch_) {
    const double hz = sink->telemetry_hz.load(std::memory_order_relaxed);
    if (hz <= 0.0) continue;
    if (hz != sink->decimator_rate_) {
      sink->decimator_.set_rate(hz);
      sink->decimator_.reset();
      sink->decimator_rate_ = hz;
    }
    TelemetrySample out;
    if (sink->decimator_.add(base, out)) sink->on_telemetry(out);
  }
}

void StreamHub::publish_event(json ev) {
  auto shared = std::make_shared<const json>(std::move(ev));
  for (auto& sink : live_sinks())
    if (sink->events.load(std::memory_order_relaxed)) sink->on_event(shared);
}

json telemetry_json(const TelemetrySample& s, std::uint64_t dropped) {
  auto plane = [&](std::size_t p) {
    return json{{"x_um", s.monitored_m[2 * p] * 1e6}, {"y_um", s.monitored_m[2 * p + 1] * 1e6}};
  };
  return {{"type", "telemetry"},
          {"t_s", s.t_s},
          {"speed_rpm", rad_s_to_rpm(s.speed_rad_s)},
          {"planes", {{"amb1", plane(0)}, {"disk", plane(1)}, {"amb2", plane(2)}}},
          {"currents_A", s.current_A},
          {"lifecycle", loop::to_string(s.lifecycle)},
          {"dropped", dropped}};
}

}  // namespace amb::daemon
