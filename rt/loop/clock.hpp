// The two clocks of the loop driver.
//
// DESIGN.md §1: one step function, many drivers; only the clock and the I/O
// backend change. run_loop() (loop.hpp) is a template on the clock, so the same
// code runs
//  - against MonotonicClock: sleep_until() is clock_nanosleep(CLOCK_MONOTONIC,
//    TIMER_ABSTIME), so ticks are scheduled on absolute deadlines and sleeping
//    late never accumulates drift;
//  - against VirtualClock: time is a counter the driver moves to each deadline,
//    sleep_until() returns at once, and a campaign or test runs as fast as the
//    CPU allows while seeing exactly the same tick times.
// A template (static polymorphism) rather than a virtual interface because the
// clock is chosen once per run and its calls sit on the hot path; the clock is
// never swapped while running.
//
// Both clocks count int64 nanoseconds. The loop derives tick times as
// k * period_ns in integers, so t = N T holds exactly after N ticks, where
// accumulating t += T in double would drift.
#pragma once

#include <time.h>

#include <cerrno>
#include <cstdint>

namespace amb::loop {

/// Nanoseconds of CLOCK_MONOTONIC (the host's steady clock).
inline std::int64_t monotonic_now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

class MonotonicClock {
 public:
  static constexpr bool kVirtual = false;

  [[nodiscard]] std::int64_t now_ns() const noexcept { return monotonic_now_ns(); }

  /// Sleeps until the absolute deadline (restarts after signals).
  void sleep_until(std::int64_t deadline_ns) noexcept {
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(deadline_ns / 1'000'000'000);
    ts.tv_nsec = static_cast<long>(deadline_ns % 1'000'000'000);
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
  }
};

/// Simulated time. It moves only when the driver sleeps (to the deadline) or
/// when someone calls advance() -- a test uses that to emulate a tick whose
/// computation took longer than the period.
class VirtualClock {
 public:
  static constexpr bool kVirtual = true;

  explicit VirtualClock(std::int64_t start_ns = 0) noexcept : now_ns_(start_ns) {}

  [[nodiscard]] std::int64_t now_ns() const noexcept { return now_ns_; }
  void sleep_until(std::int64_t deadline_ns) noexcept {
    if (deadline_ns > now_ns_) now_ns_ = deadline_ns;
  }
  void advance(std::int64_t dt_ns) noexcept { now_ns_ += dt_ns; }

 private:
  std::int64_t now_ns_;
};

}  // namespace amb::loop
