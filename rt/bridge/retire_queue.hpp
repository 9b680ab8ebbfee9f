// Retire queue: the RT thread hands objects back to be destroyed elsewhere.
//
// The RT thread may stop using a heap object (a replaced controller) but must
// not call delete: free() can take a lock and return pages to the kernel. It
// pushes the pointer here instead, and the owning non-RT thread deletes it in
// collect(). The queue is an SpscRing of raw pointers, so retire() is lock-free
// and never allocates; it fails (returns false) only when the ring is full, in
// which case the caller keeps ownership. Callers that must always be able to
// retire (a safety trip) check free_slots() before accepting new objects, see
// rt/loop/controller_mailbox.hpp.
#pragma once

#include <cstddef>
#include <memory>

#include "rt/bridge/spsc_ring.hpp"

namespace amb::bridge {

template <class T>
class RetireQueue {
 public:
  explicit RetireQueue(std::size_t capacity) : ring_(capacity) {}
  RetireQueue(const RetireQueue&) = delete;
  RetireQueue& operator=(const RetireQueue&) = delete;

  /// Deletes whatever was retired but not yet collected.
  ~RetireQueue() { collect(); }

  // ---- RT side (producer) ----

  /// Hands `object` over for deletion. false (ownership stays with the caller)
  /// when the queue is full; nullptr is accepted and ignored.
  bool retire(T* object) noexcept {
    if (object == nullptr) return true;
    return ring_.push(object);
  }

  /// Slots free for retire() (lower bound).
  [[nodiscard]] std::size_t free_slots() noexcept { return ring_.free_slots(); }

  // ---- owner side (consumer, non-RT) ----

  /// Deletes every retired object; returns how many.
  std::size_t collect() {
    std::size_t n = 0;
    T* p = nullptr;
    while (ring_.pop(p)) {
      std::unique_ptr<T> owned(p);
      ++n;
    }
    return n;
  }

  [[nodiscard]] std::uint64_t retired_total() const noexcept { return ring_.pushed(); }
  [[nodiscard]] std::uint64_t rejected_total() const noexcept { return ring_.dropped(); }

 private:
  SpscRing<T*> ring_;
};

}  // namespace amb::bridge
