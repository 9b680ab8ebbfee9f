// The rig's event log: every trip, swap, fallback, override, refused
// activation, command and fault, with time, shaft speed, controller and
// cause -- stored (rig_events table), sent to WebSocket subscribers as
// {type: "rig_event", event}, and written to stderr when it is an alarm.
//
// record() never blocks on the database: it queues, and one writer thread
// commits each event in its own statement (synchronous=FULL), then publishes
// it. So the telemetry consumer and the HTTP handlers that record events
// never wait for an fsync. The queue is bounded; beyond it events are counted
// as dropped (reported in the rig state), never silently lost.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>

#include "daemon/storage/store.hpp"
#include "daemon/stream/hub.hpp"

namespace amb::daemon {

class EventLog {
 public:
  EventLog(Store& store, StreamHub& hub, std::size_t capacity = 4096);
  ~EventLog();
  EventLog(const EventLog&) = delete;
  EventLog& operator=(const EventLog&) = delete;

  void record(Store::RigEvent e);
  /// Waits until every event recorded so far is stored (tests, shutdown).
  void flush();
  /// The newest alarm since the last clear_alarm() (as stored), or null.
  [[nodiscard]] nlohmann::json alarm() const;
  /// The id of the newest event stored when the alarm was last cleared (0:
  /// never). A reader that shows an alarm with a larger id keeps showing it
  /// on a state that says `alarm: null` -- that state was taken before the
  /// alarm was stored, not after a clear.
  [[nodiscard]] std::int64_t alarm_cleared_through() const;
  void clear_alarm();
  [[nodiscard]] std::uint64_t dropped() const;

 private:
  void writer();

  Store& store_;
  StreamHub& hub_;
  std::size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable cv_, idle_cv_;
  std::deque<Store::RigEvent> queue_;
  bool stopping_ = false, writing_ = false;
  std::uint64_t dropped_ = 0;
  nlohmann::json alarm_;
  std::int64_t last_stored_id_ = 0, cleared_through_ = 0;
  std::thread thread_;
};

}  // namespace amb::daemon
