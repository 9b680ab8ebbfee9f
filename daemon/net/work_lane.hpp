// A handler pool with a bounded queue and a waiting-time limit: one "lane"
// of the HTTP server (DESIGN.md section 8, control before computation).
//
// The server runs two: the control lane (rig commands, rig state, health,
// small reads; never refuses, never times out) and the compute lane (model
// modes and Campbell, model creation, run starts, big results). They are
// separate threads, so a control request never waits behind a computation,
// whatever the compute lane holds. The compute lane sheds load instead of
// queueing it without end: beyond `max_queued` waiting jobs a new one is
// refused at once (the server answers 503 + Retry-After), and a job that
// waited longer than `max_wait` is not run at all (its `expired` callback
// answers 503 instead: whoever asked has likely given up, and computing it
// anyway only delays the ones behind it). Its threads also run at a higher
// nice value, and the control lane's (and the io threads') at a lower one
// where permitted (CAP_SYS_NICE), so on a loaded host the control path wins
// the CPU.
//
// No Beast and no HTTP here: jobs are plain callables, unit-tested alone.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

namespace amb::daemon {

struct WorkLaneOptions {
  std::string name = "lane";
  int threads = 2;
  std::size_t max_queued = 0;              ///< jobs waiting at most; 0: unbounded
  std::chrono::milliseconds max_wait{0};   ///< longest wait before a job is dropped; 0: no limit
  int nice = 0;  ///< added to the lane threads' nice value (Linux, per thread; < 0 needs CAP_SYS_NICE)
};

/// Adds `increment` to the calling thread's nice value (clamped to -20..19);
/// false when not permitted (a negative increment without CAP_SYS_NICE).
bool adjust_thread_nice(int increment);

class WorkLane {
 public:
  using Job = std::function<void()>;
  enum class Admission { kQueued, kFull, kStopped };

  explicit WorkLane(WorkLaneOptions options);
  ~WorkLane();  ///< stop() with an unlimited grace
  WorkLane(const WorkLane&) = delete;
  WorkLane& operator=(const WorkLane&) = delete;

  /// Queues `run`; on a lane thread it runs, or `expired` runs instead when
  /// the job waited longer than max_wait. kFull: max_queued jobs are waiting.
  Admission submit(Job run, Job expired = {});

  /// No new jobs; waiting ones are dropped without a call. Waits up to
  /// `grace` for running jobs and joins the threads; false when a job was
  /// still running (its thread is detached, and keeps what it references).
  bool stop(std::chrono::milliseconds grace);

  struct Stats {
    std::size_t queued = 0, running = 0;
    std::uint64_t completed = 0, expired = 0, refused = 0;
    double mean_run_s = 0;  ///< exponential average of the jobs' run time
  };
  [[nodiscard]] Stats stats() const;
  /// Seconds a refused client should wait: the time for the lane to drain
  /// what it holds now, from the average run time (1 s at least, 120 at most).
  [[nodiscard]] int retry_after_s() const;
  [[nodiscard]] const WorkLaneOptions& options() const noexcept { return options_; }

  struct State;  ///< shared with the lane's threads (opaque; work_lane.cpp)

 private:
  WorkLaneOptions options_;
  std::shared_ptr<State> state_;
};

}  // namespace amb::daemon
