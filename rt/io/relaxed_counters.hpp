// Event counters that one thread bumps and any thread reads: UdpBackend's
// (bumped on the loop thread) and UdpRigPeer's (bumped on its serve thread).
//
// Why this shape. Readers want a plain struct of std::uint64_t fields
// (UdpCounters, UdpRigPeerCounters), so that struct is also the live storage,
// and every access to a live field goes through std::atomic_ref: no data race,
// and no second, atomic copy of the field list to keep in step with the plain
// one. Relaxed order, because a count orders nothing. A bump is a relaxed load
// plus a relaxed store, not a read-modify-write: there is one writer, and on
// the RT thread a locked instruction per event would buy nothing.
//
// The counters struct lists its fields once more as member pointers,
// `static constexpr std::array kFields`, which is how snapshot() copies them;
// the static_assert below catches a field missing from that list.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>

namespace amb::io {

template <class Counters>
class RelaxedCounters {
  static_assert(sizeof(Counters) == Counters::kFields.size() * sizeof(std::uint64_t),
                "every field of the counters struct must be in its kFields list");
  static_assert(alignof(Counters) >= std::atomic_ref<std::uint64_t>::required_alignment);

 public:
  using Field = std::uint64_t Counters::*;

  /// Adds `by` to one counter (the writer thread only).
  void bump(Field field, std::uint64_t by = 1) noexcept {
    std::atomic_ref<std::uint64_t> a(live_.*field);
    a.store(a.load(std::memory_order_relaxed) + by, std::memory_order_relaxed);
  }

  /// A copy of every counter (any thread); each field is read atomically, the
  /// set of them is not one instant.
  [[nodiscard]] Counters snapshot() const noexcept {
    Counters s{};
    for (const Field f : Counters::kFields)
      s.*f = std::atomic_ref<std::uint64_t>(live_.*f).load(std::memory_order_relaxed);
    return s;
  }

 private:
  mutable Counters live_{};  // mutable: atomic_ref<T> needs a non-const T, even to load
};

}  // namespace amb::io
