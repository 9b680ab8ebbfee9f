// Lock-free triple buffer: one writer publishes whole values, one reader takes
// the newest.
//
// Commands and parameter sets go from the daemon to the RT thread this way
// (DESIGN.md §3). Only the latest value matters (a speed set-point, the next
// controller), so intermediate publications may be skipped: newest wins. Three
// slots are enough for neither side ever to wait: the writer owns `back`, the
// reader owns `front`, and `middle` is exchanged atomically between them with a
// "dirty" bit that says it holds a publication the reader has not taken yet.
//
// - publish(): the writer swaps its back slot into the middle (setting dirty)
//   and gets the old middle as its new back slot. If that old middle was still
//   dirty, it is a publication the reader never saw (superseded); publish()
//   returns true and back() now holds it, so a writer that publishes owning
//   handles (raw pointers) can reclaim them. If it was not dirty, back() holds a
//   value the reader already consumed: the writer must treat it as garbage.
// - take(): if middle is dirty, the reader swaps its front slot in and the
//   newest value becomes front(). The acquire/release exchange makes the
//   writer's slot contents visible to the reader.
//
// No allocation after construction; T needs only copy assignment that does not
// allocate (trivially copyable types, bounded Eigen matrices, pointers). The
// value in front() stays stable until the reader's next take().
#pragma once

#include <atomic>
#include <cstdint>

#include "rt/bridge/spsc_ring.hpp"  // kCacheLine

namespace amb::bridge {

template <class T>
class TripleBuffer {
 public:
  TripleBuffer() = default;
  /// All three slots start as copies of `initial`; front() returns it until the
  /// first publication is taken.
  explicit TripleBuffer(const T& initial) : slots_{Slot{initial}, Slot{initial}, Slot{initial}} {}

  TripleBuffer(const TripleBuffer&) = delete;
  TripleBuffer& operator=(const TripleBuffer&) = delete;

  // ---- writer side (exactly one thread) ----

  /// The writer's private slot; fill it, then publish().
  [[nodiscard]] T& back() noexcept { return slots_[back_].value; }

  /// Makes back() the newest value. Returns true when the previous publication
  /// had not been taken by the reader; back() then holds that superseded value.
  bool publish() noexcept {
    const std::uint8_t old = middle_.exchange(static_cast<std::uint8_t>(back_ | kDirty), std::memory_order_acq_rel);
    back_ = static_cast<std::uint8_t>(old & kIndexMask);
    return (old & kDirty) != 0;
  }

  /// back() = value; publish(). Returns publish()'s result.
  bool write(const T& value) noexcept {
    back() = value;
    return publish();
  }

  // ---- reader side (exactly one thread) ----

  /// If a new value was published since the last take(), makes it front() and
  /// returns true; otherwise leaves front() unchanged and returns false.
  bool take() noexcept {
    if ((middle_.load(std::memory_order_relaxed) & kDirty) == 0) return false;
    const std::uint8_t old = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = static_cast<std::uint8_t>(old & kIndexMask);
    return true;
  }

  /// The newest value the reader has taken.
  [[nodiscard]] const T& front() const noexcept { return slots_[front_].value; }
  [[nodiscard]] T& front_mut() noexcept { return slots_[front_].value; }

  // ---- any thread ----

  /// True when a publication is waiting to be taken (a snapshot).
  [[nodiscard]] bool has_new() const noexcept { return (middle_.load(std::memory_order_relaxed) & kDirty) != 0; }

 private:
  static constexpr std::uint8_t kIndexMask = 0x3;
  static constexpr std::uint8_t kDirty = 0x4;

  struct alignas(kCacheLine) Slot {
    T value{};
  };

  Slot slots_[3]{};
  alignas(kCacheLine) std::atomic<std::uint8_t> middle_{1};
  alignas(kCacheLine) std::uint8_t back_ = 2;   // writer-private
  alignas(kCacheLine) std::uint8_t front_ = 0;  // reader-private
};

}  // namespace amb::bridge
