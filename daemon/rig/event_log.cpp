#include "daemon/rig/event_log.hpp"

#include <cstdio>

namespace amb::daemon {

using nlohmann::json;

namespace {
// A daemon starts with no alarm: whatever the log holds from before counts as cleared.
std::int64_t newest_event_id(Store& store) {
  try {
    const Page p = store.rig_events(std::nullopt, 1);
    if (!p.items.empty()) return p.items.front().value("id", std::int64_t{0});
  } catch (const std::exception&) {
  }
  return 0;
}
}  // namespace

EventLog::EventLog(Store& store, StreamHub& hub, std::size_t capacity)
    : store_(store),
      hub_(hub),
      capacity_(capacity),
      last_stored_id_(newest_event_id(store)),
      cleared_through_(last_stored_id_),
      thread_([this] { writer(); }) {}

EventLog::~EventLog() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void EventLog::record(Store::RigEvent e) {
  {
    std::lock_guard lock(mutex_);
    if (queue_.size() >= capacity_) {
      ++dropped_;
      return;
    }
    queue_.push_back(std::move(e));
  }
  cv_.notify_one();
}

void EventLog::flush() {
  std::unique_lock lock(mutex_);
  idle_cv_.wait(lock, [this] { return queue_.empty() && !writing_; });
}

json EventLog::alarm() const {
  std::lock_guard lock(mutex_);
  return alarm_;
}

std::int64_t EventLog::alarm_cleared_through() const {
  std::lock_guard lock(mutex_);
  return cleared_through_;
}

void EventLog::clear_alarm() {
  std::lock_guard lock(mutex_);
  alarm_ = nullptr;
  cleared_through_ = last_stored_id_;
}

std::uint64_t EventLog::dropped() const {
  std::lock_guard lock(mutex_);
  return dropped_;
}

void EventLog::writer() {
  std::unique_lock lock(mutex_);
  for (;;) {
    cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
    if (queue_.empty()) {
      if (stopping_) return;
      continue;
    }
    Store::RigEvent e = std::move(queue_.front());
    queue_.pop_front();
    writing_ = true;
    lock.unlock();
    json stored;
    try {
      stored = store_.insert_rig_event(e);
    } catch (const std::exception& ex) {
      // The database is gone (shutdown) or failing: the event still reaches
      // the operator through stderr and the stream.
      std::fprintf(stderr, "ambd: rig event not stored (%s): %s %s\n", ex.what(), e.kind.c_str(), e.cause.c_str());
      stored = {{"id", nullptr}, {"kind", e.kind}, {"severity", e.severity}, {"cause", e.cause}, {"detail", e.detail}};
    }
    if (e.severity == "alarm") {
      std::fprintf(stderr, "ambd: ALARM %s %s at %.0f rpm (controller %s): %s\n", e.kind.c_str(), e.cause.c_str(),
                   e.speed_rpm.value_or(0.0), e.controller.c_str(), e.detail.dump().c_str());
      std::fflush(stderr);
    }
    // The alarm is in the rig state before the stream announces it: a page
    // that sees the event and then polls finds it there.
    lock.lock();
    if (stored.contains("id") && stored["id"].is_number_integer()) last_stored_id_ = stored["id"].get<std::int64_t>();
    if (e.severity == "alarm") alarm_ = stored;
    lock.unlock();
    hub_.publish_event({{"type", "rig_event"}, {"event", stored}});
    lock.lock();
    writing_ = false;
    if (queue_.empty()) idle_cv_.notify_all();
  }
}

}  // namespace amb::daemon
