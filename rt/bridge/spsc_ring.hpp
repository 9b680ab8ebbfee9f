// Fixed-capacity lock-free single-producer / single-consumer ring.
//
// This is how telemetry leaves the 10 kHz thread (DESIGN.md §3): the RT thread
// is the producer and must never wait for the daemon, so a full ring drops the
// new element and counts the drop instead of blocking or overwriting. The
// daemon thread is the consumer and drains in bulk.
//
// Why it looks like this:
// - Indices are free-running 64-bit counters (never wrapped; 2^64 pushes at
//   10 kHz is ~58 million years); the slot is `index & mask`, so the capacity
//   is a power of two. full <=> head - tail == capacity, empty <=> head == tail.
// - head_ is written only by the producer, tail_ only by the consumer. A push
//   publishes the slot with a release store of head_, which the consumer reads
//   with acquire; a pop hands the slot back with a release store of tail_.
// - Each side keeps a cached copy of the other side's index, so the common
//   case touches only its own cache line (Rigtorp's SPSCQueue, folly's
//   ProducerConsumerQueue). Producer, consumer and counters each sit on their
//   own cache line to avoid false sharing.
// - The storage is allocated once in the constructor (off the RT thread);
//   push/pop never allocate. T must be trivially copyable so a slot copy is a
//   memcpy that cannot throw.
// - Counters (pushed, dropped) are written by the producer only and can be read
//   from any thread (relaxed atomics: they are statistics, not synchronisation).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <type_traits>

#include "rt/core/error.hpp"

namespace amb::bridge {

/// Size of a destructive-interference region. 64 bytes on x86-64 and most
/// ARMv8 cores; std::hardware_destructive_interference_size is not used
/// because GCC warns that its value is ABI-unstable.
inline constexpr std::size_t kCacheLine = 64;

template <class T>
class SpscRing {
  static_assert(std::is_trivially_copyable_v<T>, "SpscRing<T>: T must be trivially copyable");

 public:
  /// `capacity` must be a power of two >= 2; throws ConfigError otherwise.
  /// Allocates the storage (call off the RT thread).
  explicit SpscRing(std::size_t capacity)
      : capacity_(checked_capacity(capacity)), mask_(capacity - 1), slots_(new T[capacity]()) {}

  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;

  // ---- producer side (exactly one thread) ----

  /// Appends `value`; when the ring is full the value is dropped, the drop is
  /// counted and false is returned. Never blocks, never allocates.
  bool push(const T& value) noexcept {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    if (head - cached_tail_ >= capacity_) {
      cached_tail_ = tail_.load(std::memory_order_acquire);
      if (head - cached_tail_ >= capacity_) {
        dropped_.store(dropped_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
        return false;
      }
    }
    slots_[head & mask_] = value;
    head_.store(head + 1, std::memory_order_release);
    pushed_.store(pushed_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
    return true;
  }

  /// Free slots as seen by the producer (exact lower bound: the consumer can
  /// only free more concurrently).
  [[nodiscard]] std::size_t free_slots() noexcept {
    cached_tail_ = tail_.load(std::memory_order_acquire);
    return capacity_ - static_cast<std::size_t>(head_.load(std::memory_order_relaxed) - cached_tail_);
  }

  // ---- consumer side (exactly one thread) ----

  /// Takes the oldest element into `out`; false when empty.
  bool pop(T& out) noexcept {
    const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == cached_head_) {
      cached_head_ = head_.load(std::memory_order_acquire);
      if (tail == cached_head_) return false;
    }
    out = slots_[tail & mask_];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  /// Takes up to `max_count` of the oldest elements into out[0..n); returns n.
  std::size_t pop_bulk(T* out, std::size_t max_count) noexcept {
    const std::uint64_t tail = tail_.load(std::memory_order_relaxed);
    cached_head_ = head_.load(std::memory_order_acquire);
    const auto available = static_cast<std::size_t>(cached_head_ - tail);
    const std::size_t n = available < max_count ? available : max_count;
    for (std::size_t i = 0; i < n; ++i) out[i] = slots_[(tail + i) & mask_];
    tail_.store(tail + n, std::memory_order_release);
    return n;
  }

  // ---- any thread ----

  [[nodiscard]] std::size_t capacity() const noexcept { return capacity_; }
  /// Elements currently queued (a snapshot; exact only when both sides are idle).
  [[nodiscard]] std::size_t size_approx() const noexcept {
    const std::uint64_t tail = tail_.load(std::memory_order_acquire);
    const std::uint64_t head = head_.load(std::memory_order_acquire);
    return head >= tail ? static_cast<std::size_t>(head - tail) : 0;
  }
  /// Elements accepted by push() since construction.
  [[nodiscard]] std::uint64_t pushed() const noexcept { return pushed_.load(std::memory_order_relaxed); }
  /// Elements rejected by push() because the ring was full.
  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_.load(std::memory_order_relaxed); }

 private:
  static std::size_t checked_capacity(std::size_t c) {
    if (c < 2 || (c & (c - 1)) != 0)
      throw ConfigError("capacity", "SPSC ring capacity must be a power of two >= 2, got " + std::to_string(c));
    return c;
  }

  // Immutable after construction; shared read-only by both sides.
  const std::size_t capacity_;
  const std::uint64_t mask_;
  const std::unique_ptr<T[]> slots_;

  alignas(kCacheLine) std::atomic<std::uint64_t> head_{0};  // producer writes
  std::uint64_t cached_tail_ = 0;                           // producer-private
  alignas(kCacheLine) std::atomic<std::uint64_t> tail_{0};  // consumer writes
  std::uint64_t cached_head_ = 0;                           // consumer-private
  alignas(kCacheLine) std::atomic<std::uint64_t> pushed_{0};
  std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace amb::bridge
