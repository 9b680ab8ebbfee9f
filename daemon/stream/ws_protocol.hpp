// The WebSocket protocol of docs/API.md, without sockets: parsing what a
// client sends, and the bounded per-session write queue.
//
// Parsing never throws: a bad message becomes {type:"error", detail} for the
// client and the connection stays (API contract), so the fuzz target
// (tests/fuzz/ws_message_fuzz.cpp) can feed it anything.
//
// The queue holds serialised frames. Telemetry is droppable: when the queue
// already holds `telemetry_limit` telemetry frames a new one is dropped and
// counted (a slow client sees gaps and a growing `dropped`, never a growing
// daemon). Events (run_*, rig_state, error, hello, pong) are never dropped;
// a client so slow that `event_limit` events pile up is disconnected instead
// (overflowed() tells the session), because silently losing an event would
// leave its dashboard wrong without knowing it.
#pragma once

#include <cstdint>
#include <deque>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace amb::daemon {

struct ClientMessage {
  enum class Type { kSubscribe, kUnsubscribe, kPing, kInvalid } type = Type::kInvalid;
  double telemetry_hz = 30.0;
  bool events = true;
  std::string detail;  ///< kInvalid: why
};

/// Validates against schema/api_ws_client_message.schema.json.
ClientMessage parse_client_message(std::string_view text) noexcept;

/// Upper bound of telemetry_hz (the hub's base rate).
constexpr double kMaxTelemetryHz = 1000.0;

class WriteQueue {
 public:
  explicit WriteQueue(std::size_t telemetry_limit = 32, std::size_t event_limit = 100000)
      : telemetry_limit_(telemetry_limit), event_limit_(event_limit) {}

  /// false: dropped (and counted).
  bool push_telemetry(std::string frame);
  void push_event(std::string frame);
  [[nodiscard]] bool empty() const noexcept { return q_.empty(); }
  [[nodiscard]] std::size_t size() const noexcept { return q_.size(); }
  /// The frame to write next; pop() after the write completed.
  [[nodiscard]] const std::string& front() const { return q_.front().text; }
  void pop();
  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_; }
  [[nodiscard]] bool overflowed() const noexcept { return events_ > event_limit_; }

 private:
  struct Item {
    std::string text;
    bool telemetry;
  };
  std::deque<Item> q_;
  std::size_t telemetry_limit_, event_limit_;
  std::size_t telemetry_ = 0, events_ = 0;
  std::uint64_t dropped_ = 0;
};

}  // namespace amb::daemon
