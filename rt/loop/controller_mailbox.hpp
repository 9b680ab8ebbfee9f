// How a new controller travels to the RT thread and the old one comes back.
//
// The daemon builds a Controller on the heap (validation may throw there) and
// offer()s it. The pointer travels through a TripleBuffer<Controller*>: the
// loop takes only the newest at the start of a tick. A controller offered and
// then superseded before the loop took it comes back to the daemon at the next
// offer() (TripleBuffer::publish() reports it) and is deleted there. The loop
// gives the controller it replaces to a RetireQueue; the daemon deletes it in
// collect(). So every Controller is deleted on the daemon thread, never on the
// RT thread, and nothing leaks.
//
// A swap must never find the retire queue full (the RT thread would have to
// keep or delete the old controller). The loop therefore takes a new
// controller only while at least kReservedRetireSlots + 1 slots are free, and
// one slot stays reserved for the safety trip, which retires the active
// controller in favour of the safe PID (rt/loop/loop.hpp).
#pragma once

#include <memory>

#include "rt/bridge/retire_queue.hpp"
#include "rt/bridge/triple_buffer.hpp"
#include "rt/control/controller.hpp"

namespace amb::loop {

class ControllerMailbox {
 public:
  static constexpr std::size_t kReservedRetireSlots = 1;

  explicit ControllerMailbox(std::size_t retire_capacity = 16) : retired_(retire_capacity) {}
  ControllerMailbox(const ControllerMailbox&) = delete;
  ControllerMailbox& operator=(const ControllerMailbox&) = delete;

  /// Deletes a controller offered but never taken (the loop must be stopped).
  ~ControllerMailbox() {
    if (slots_.take()) {
      delete slots_.front_mut();
      slots_.front_mut() = nullptr;
    }
  }

  // ---- daemon side (one thread) ----

  /// Hands `c` to the loop; it takes effect at the start of the next tick that
  /// accepts swaps. Deletes a previously offered controller that the loop never
  /// took (superseded). Returns false when such a superseded one was deleted.
  bool offer(std::unique_ptr<control::Controller> c) {
    slots_.back() = c.release();
    if (slots_.publish()) {
      delete slots_.back();
      slots_.back() = nullptr;
      return false;
    }
    slots_.back() = nullptr;  // a value the loop already took: not ours
    return true;
  }

  /// Deletes the controllers the loop has retired; returns how many.
  std::size_t collect() { return retired_.collect(); }

  [[nodiscard]] bool pending() const noexcept { return slots_.has_new(); }

  // ---- RT side (the loop thread) ----

  /// The newest offered controller, or nullptr when none is waiting or when
  /// the retire queue has no room to take back the one it will replace.
  /// Ownership passes to the caller, who must give the replaced one to
  /// retire().
  control::Controller* take_newest() noexcept {
    if (!slots_.has_new() || retired_.free_slots() < kReservedRetireSlots + 1) return nullptr;
    if (!slots_.take()) return nullptr;
    control::Controller* c = slots_.front_mut();
    slots_.front_mut() = nullptr;
    return c;
  }

  /// Gives `c` back to be deleted by the daemon. false only if the queue is
  /// full (ruled out for the loop's use by the reservation above).
  bool retire(control::Controller* c) noexcept { return retired_.retire(c); }

  [[nodiscard]] std::uint64_t retired_total() const noexcept { return retired_.retired_total(); }

 private:
  bridge::TripleBuffer<control::Controller*> slots_{nullptr};
  bridge::RetireQueue<control::Controller> retired_;
};

}  // namespace amb::loop
