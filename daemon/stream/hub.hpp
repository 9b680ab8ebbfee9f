// Fan-out of rig telemetry and run/rig events to WebSocket sessions (and
// to in-process recorders).
//
// The rig's consumer thread drains the loop's SPSC ring in bulk (10 kHz of
// frames) and hands the frames to publish_frames(). The hub first folds them
// into 1 kHz base samples, then each subscriber's Decimator folds base
// samples into buckets of its own rate (telemetry_hz). Folding keeps, per
// plane, the (x, y) sample of largest radius in the bucket (peaks survive,
// and x and y stay of one instant: per-channel extremes put an orbit's points
// at the corners of its bounding box), per current channel the value of
// largest magnitude; max of max is max, so two stages lose nothing.
//
// Subscribers are weak pointers (Beast chat-multi): publish copies the list
// under the mutex and calls the sinks outside it, so a slow or dying session
// never blocks the rig thread behind the lock, and a destroyed session simply
// disappears from the list. Sinks must be thread-safe: a WebSocket session
// posts to its strand and its bounded queue decides what to drop.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <vector>

#include "rt/loop/loop.hpp"

namespace amb::daemon {

struct TelemetrySample {
  double t_s = 0.0;
  double speed_rad_s = 0.0;
  std::array<double, 6> monitored_m{};  ///< AMB1 x, y, disk x, y, AMB2 x, y
  std::array<double, 4> current_A{};
  loop::LifecycleState lifecycle = loop::LifecycleState::kUnconfigured;
  int frames = 0;  ///< loop frames folded into this sample
};

/// Folds samples into buckets of 1/rate_hz seconds keeping the extreme of
/// largest magnitude per channel. Not thread-safe (one producer).
class Decimator {
 public:
  void set_rate(double rate_hz) noexcept { rate_hz_ = rate_hz; }
  [[nodiscard]] double rate_hz() const noexcept { return rate_hz_; }
  /// Adds `s`; returns true and fills `out` when a bucket closed with it.
  bool add(const TelemetrySample& s, TelemetrySample& out) noexcept;
  void reset() noexcept { open_ = false; }

 private:
  double rate_hz_ = 0.0;
  bool open_ = false;
  double bucket_end_s_ = 0.0;
  TelemetrySample acc_{};
};

/// Folds one more sample into an accumulator (largest magnitude wins; time,
/// speed and lifecycle are the newest).
void fold_sample(TelemetrySample& acc, const TelemetrySample& s) noexcept;

class StreamSink {
 public:
  virtual ~StreamSink() = default;
  /// A closed bucket of this sink's rate (called on the rig consumer thread).
  virtual void on_telemetry(const TelemetrySample& s) = 0;
  /// A run or rig event `{type, ...}` (no seq yet; any thread).
  virtual void on_event(const std::shared_ptr<const nlohmann::json>& ev) = 0;

  /// 0: no telemetry. Set by the session, read by the hub.
  std::atomic<double> telemetry_hz{0.0};
  std::atomic<bool> events{false};

 private:
  friend class StreamHub;
  Decimator decimator_;  // hub (consumer thread) only
  double decimator_rate_ = -1.0;
};

class StreamHub {
 public:
  void add(const std::shared_ptr<StreamSink>& sink);
  /// Rig consumer thread only.
  void publish_frames(const loop::TelemetryFrame* frames, std::size_t n);
  /// Any thread.
  void publish_event(nlohmann::json ev);
  [[nodiscard]] std::size_t subscriber_count();
  [[nodiscard]] std::uint64_t base_samples() const noexcept { return base_samples_.load(); }

  static constexpr double kBaseRateHz = 1000.0;

 private:
  std::vector<std::shared_ptr<StreamSink>> live_sinks();
  void deliver(const TelemetrySample& base);

  std::mutex mutex_;
  std::vector<std::weak_ptr<StreamSink>> sinks_;
  // consumer thread only
  Decimator base_{};
  bool base_init_ = false;
  std::vector<std::shared_ptr<StreamSink>> scratch_;
  std::atomic<std::uint64_t> base_samples_{0};
};

/// The telemetry message of docs/API.md (without seq).
nlohmann::json telemetry_json(const TelemetrySample& s, std::uint64_t dropped);

}  // namespace amb::daemon
