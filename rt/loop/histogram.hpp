// Preallocated log-linear latency histogram (nanoseconds).
//
// The loop records wake latency and compute time of every tick (DESIGN.md §3,
// cyclictest's histogram). record() runs on the RT thread, so it is a few
// integer operations on a fixed array: no allocation, no lock, no floating
// point. The layout is HdrHistogram's idea reduced to one parameter:
//
//   values 0 .. 2*S-1         one bucket per value (exact),          S = 16
//   values in [2^e, 2^(e+1))  S buckets of width 2^(e-4), for e >= 5
//
// so every bucket is at most 1/16 = 6.25 % wide relative to its lower edge,
// over the whole uint64 range, in 976 buckets (7.8 KiB). Percentiles return
// the upper edge of the bucket holding the requested rank, clamped to the
// exact maximum: a conservative estimate, at most 6.25 % above the true
// order statistic. min, max, count and sum are exact.
//
// Readers on other threads (/health, run metadata) may call the queries while
// the RT thread records: every cell is a std::atomic written with relaxed
// single-writer increments (a plain load + store, as cheap as a non-atomic
// increment on x86-64 and ARMv8). A concurrent read is therefore a slightly
// smeared but never torn snapshot.
#pragma once

#include <array>
#include <atomic>
#include <bit>
#include <cstdint>
#include <limits>

namespace amb::loop {

class LatencyHistogram {
 public:
  static constexpr int kSubBits = 4;
  static constexpr std::uint64_t kSub = 1u << kSubBits;  // 16
  static constexpr int kBuckets = static_cast<int>(2 * kSub + (63 - kSubBits) * kSub);  // 976

  LatencyHistogram() = default;
  LatencyHistogram(const LatencyHistogram&) = delete;
  LatencyHistogram& operator=(const LatencyHistogram&) = delete;

  /// Bucket of a value (exposed for tests).
  static constexpr int bucket_of(std::uint64_t v) noexcept {
    if (v < 2 * kSub) return static_cast<int>(v);
    const int e = std::bit_width(v) - 1;  // >= 5
    const int shift = e - kSubBits;
    const auto mant = static_cast<int>((v >> shift) - kSub);  // 0 .. 15
    return static_cast<int>(2 * kSub) + (e - kSubBits - 1) * static_cast<int>(kSub) + mant;
  }
  /// Largest value that falls into bucket b.
  static constexpr std::uint64_t bucket_upper(int b) noexcept {
    if (b < static_cast<int>(2 * kSub)) return static_cast<std::uint64_t>(b);
    const int rel = b - static_cast<int>(2 * kSub);
    const int e = rel / static_cast<int>(kSub) + kSubBits + 1;
    const auto mant = static_cast<std::uint64_t>(rel % static_cast<int>(kSub));
    const int shift = e - kSubBits;
    const std::uint64_t lower = (kSub + mant) << shift;
    return lower + ((std::uint64_t{1} << shift) - 1);
  }

  /// RT thread only (single writer). Negative values are recorded as 0.
  void record(std::int64_t value_ns) noexcept {
    const std::uint64_t v = value_ns < 0 ? 0 : static_cast<std::uint64_t>(value_ns);
    bump(counts_[static_cast<std::size_t>(bucket_of(v))], 1);
    bump(count_, 1);
    bump(sum_, v);
    if (v > max_.load(std::memory_order_relaxed)) max_.store(v, std::memory_order_relaxed);
    if (v < min_.load(std::memory_order_relaxed)) min_.store(v, std::memory_order_relaxed);
  }

  /// Writer thread, while nobody records: back to empty.
  void reset() noexcept {
    for (auto& c : counts_) c.store(0, std::memory_order_relaxed);
    count_.store(0, std::memory_order_relaxed);
    sum_.store(0, std::memory_order_relaxed);
    max_.store(0, std::memory_order_relaxed);
    min_.store(std::numeric_limits<std::uint64_t>::max(), std::memory_order_relaxed);
  }

  [[nodiscard]] std::uint64_t count() const noexcept { return count_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t max() const noexcept { return max_.load(std::memory_order_relaxed); }
  /// Exact minimum; 0 when empty.
  [[nodiscard]] std::uint64_t min() const noexcept {
    return count() == 0 ? 0 : min_.load(std::memory_order_relaxed);
  }
  [[nodiscard]] double mean() const noexcept {
    const auto n = count();
    return n == 0 ? 0.0 : static_cast<double>(sum_.load(std::memory_order_relaxed)) / static_cast<double>(n);
  }

  /// Value at quantile q in [0, 1] (q = 0.5: median, 0.99: p99); 0 when empty.
  /// The smallest bucket upper edge with at least ceil(q * count) values at or
  /// below it, clamped to max(); see the header for the error bound.
  [[nodiscard]] std::uint64_t percentile(double q) const noexcept {
    const std::uint64_t n = count();
    if (n == 0) return 0;
    if (q <= 0.0) return min();
    if (q >= 1.0) return max();
    auto rank = static_cast<std::uint64_t>(q * static_cast<double>(n));
    if (static_cast<double>(rank) < q * static_cast<double>(n)) ++rank;  // ceil
    if (rank == 0) rank = 1;
    std::uint64_t seen = 0;
    for (int b = 0; b < kBuckets; ++b) {
      seen += counts_[static_cast<std::size_t>(b)].load(std::memory_order_relaxed);
      if (seen >= rank) {
        const std::uint64_t up = bucket_upper(b);
        const std::uint64_t mx = max();
        return up < mx ? up : mx;
      }
    }
    return max();
  }

  [[nodiscard]] std::uint64_t bucket_count(int b) const noexcept {
    return counts_[static_cast<std::size_t>(b)].load(std::memory_order_relaxed);
  }

 private:
  static void bump(std::atomic<std::uint64_t>& a, std::uint64_t by) noexcept {
    a.store(a.load(std::memory_order_relaxed) + by, std::memory_order_relaxed);
  }

  std::array<std::atomic<std::uint64_t>, kBuckets> counts_{};
  std::atomic<std::uint64_t> count_{0};
  std::atomic<std::uint64_t> sum_{0};
  std::atomic<std::uint64_t> max_{0};
  std::atomic<std::uint64_t> min_{std::numeric_limits<std::uint64_t>::max()};
};

}  // namespace amb::loop
