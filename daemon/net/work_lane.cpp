#include "daemon/net/work_lane.hpp"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <mutex>
#include <thread>
#include <vector>

namespace amb::daemon {

using Clock = std::chrono::steady_clock;

struct WorkLane::State {
  struct Item {
    Job run, expired;
    Clock::time_point enqueued;
  };
  std::mutex mutex;
  std::condition_variable work_cv, idle_cv;
  std::deque<Item> queue;
  std::vector<std::thread> threads;
  bool stopping = false;
  Stats stats;
  std::atomic<bool> nice_warned{false};
};

bool adjust_thread_nice(int increment) {
  if (increment == 0) return true;
  const auto tid = static_cast<id_t>(::syscall(SYS_gettid));
  errno = 0;
  const int now = ::getpriority(PRIO_PROCESS, tid);
  if (errno != 0) return false;
  return ::setpriority(PRIO_PROCESS, tid, std::clamp(now + increment, -20, 19)) == 0;
}

namespace {


void run_guarded(const WorkLane::Job& job, const std::string& lane) {
  if (!job) return;
  try {
    job();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ambd: %s lane: a job threw: %s\n", lane.c_str(), e.what());
  } catch (...) {
    std::fprintf(stderr, "ambd: %s lane: a job threw\n", lane.c_str());
  }
}

void worker(const std::shared_ptr<WorkLane::State>& st, const WorkLaneOptions& o) {
  if (!adjust_thread_nice(o.nice) && !st->nice_warned.exchange(true))
    std::fprintf(stderr, "ambd: %s lane: nice %+d not permitted (a lower value needs CAP_SYS_NICE); runs without it\n",
                 o.name.c_str(), o.nice);
  for (;;) {
    WorkLane::State::Item item;
    {
      std::unique_lock lock(st->mutex);
      st->work_cv.wait(lock, [&] { return st->stopping || !st->queue.empty(); });
      if (st->stopping) return;
      item = std::move(st->queue.front());
      st->queue.pop_front();
      ++st->stats.running;
    }
    const auto start = Clock::now();
    const bool too_late = o.max_wait.count() > 0 && start - item.enqueued > o.max_wait;
    run_guarded(too_late ? item.expired : item.run, o.name);
    const double run_s = std::chrono::duration<double>(Clock::now() - start).count();
    std::lock_guard lock(st->mutex);
    --st->stats.running;
    if (too_late) {
      ++st->stats.expired;
    } else {
      ++st->stats.completed;
      st->stats.mean_run_s = st->stats.completed == 1 ? run_s : 0.8 * st->stats.mean_run_s + 0.2 * run_s;
    }
    st->idle_cv.notify_all();
  }
}

}  // namespace

WorkLane::WorkLane(WorkLaneOptions options) : options_(std::move(options)), state_(std::make_shared<State>()) {
  const int n = std::max(1, options_.threads);
  for (int i = 0; i < n; ++i) state_->threads.emplace_back([st = state_, o = options_] { worker(st, o); });
}

WorkLane::~WorkLane() { stop(std::chrono::milliseconds::max()); }

WorkLane::Admission WorkLane::submit(Job run, Job expired) {
  std::lock_guard lock(state_->mutex);
  if (state_->stopping) return Admission::kStopped;
  if (options_.max_queued > 0 && state_->queue.size() >= options_.max_queued) {
    ++state_->stats.refused;
    return Admission::kFull;
  }
  state_->queue.push_back({std::move(run), std::move(expired), Clock::now()});
  state_->work_cv.notify_one();
  return Admission::kQueued;
}

bool WorkLane::stop(std::chrono::milliseconds grace) {
  std::deque<State::Item> dropped;
  std::vector<std::thread> threads;
  bool idle = true;
  {
    std::unique_lock lock(state_->mutex);
    if (state_->stopping) return state_->stats.running == 0;  // stopped before: its threads are gone
    state_->stopping = true;
    dropped.swap(state_->queue);
    threads.swap(state_->threads);
    state_->work_cv.notify_all();
    auto none_running = [&] { return state_->stats.running == 0; };
    if (grace == std::chrono::milliseconds::max()) state_->idle_cv.wait(lock, none_running);
    else idle = state_->idle_cv.wait_for(lock, grace, none_running);
  }
  for (auto& t : threads) {
    if (idle) t.join();
    else t.detach();
  }
  return idle;
}

WorkLane::Stats WorkLane::stats() const {
  std::lock_guard lock(state_->mutex);
  Stats s = state_->stats;
  s.queued = state_->queue.size();
  return s;
}

int WorkLane::retry_after_s() const {
  const Stats s = stats();
  const double drain_s = s.mean_run_s * static_cast<double>(s.queued + s.running) / std::max(1, options_.threads);
  return std::clamp(static_cast<int>(std::ceil(drain_s)), 1, 120);
}

}  // namespace amb::daemon
