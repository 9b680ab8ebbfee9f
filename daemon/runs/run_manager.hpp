// Runs: the long or rig-time work clients start with POST /api/v1/runs.
//
// The manager is generic over the codec's registry (codec::run_kinds()): it
// knows a kind only by its name, request schema, needs_rig flag, cross-field
// check and function, so kinds the numerical core adds (frf, runup, ...) are
// runnable the moment they are registered. It adds one kind of its own,
// `record`, which only the daemon can do: keep the live rig's telemetry as
// float32 sample chunks.
//
// A request is validated once, where it enters (start): the body's schema,
// the inlined references (controller_id, model_id, frf_run_id), the kind's
// schema and its cross-field check (codec::RunKind::check: a run-up's
// max_rpm above its low-speed row, ...), the rig's speed limit. What fails
// there is a 422 with a JSON pointer; nothing that fails is queued.
//
// Lifecycle: queued -> running -> completed | aborted | failed, and at start
// every run a dead daemon left queued or running becomes interrupted
// (finished_at empty, last_heartbeat_at its last sign of life, no ETA).
//
// Who runs where. Only a run that drives the live rig owns it: `record`, and
// a campaign with params.live (always, on hardware). It runs on its own
// thread, one at a time (a second is refused with 409 rather than queued, so
// nobody's rig time starts unattended), and rig commands answer 409 while it
// runs. Every other run -- computation, and the rig-time kinds on a private
// simulated rig (frf, runup, step-test, paper, rig) -- waits in a bounded
// queue (max_queued_runs; beyond it start() throws QueueFull: 429 with
// Retry-After) for a pool of campaign_threads workers.
//
// Crash safety: each point the run function emits is committed in its own
// transaction before the point event goes out, progress is written at most
// every 100 ms, every running run's last_heartbeat_at is written every
// 100 ms and a rig-owning run also commits a heartbeat event, so a kill -9
// loses at most the point in flight.
//
// Resume: an frf run left interrupted, aborted or failed can be continued by
// a new run (resume(id)): the same request, which must still give the same
// params (hash), plus the committed points, which the campaign keeps and does
// not measure again (codec frf "resume"); the new run refers to the old one
// (resumed_from_run_id), which stays as it was. A new run rather than the
// same id: a run record says what one daemon did between start and end, and
// the interrupted run's record (its state, error and heartbeat) stays true.
//
// Validation from an unfinished FRF: frf_run_id may name an interrupted or
// aborted frf run; its committed points (at least min_partial_frf_points)
// are the measured FRF, marked partial, and the result says so.
//
// Rig faults: a rig-owning run is watched (daemon/runs/fault_watch.hpp); a
// fault while it runs ends it failed with the cause and the speed.
//
// Abort: the flag is passed to the run function (RunContext::abort), and the
// run is recorded as aborted at once. The campaigns (frf, runup, paper) poll
// it between points and rig (the loop run) at every tick; design, validation
// and the model kinds only before they start: one that is already computing
// finishes in the background, its further points and its result are
// discarded. The destructor joins every thread the manager started, so it
// waits for such a run function to return.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "daemon/api/http_types.hpp"
#include "daemon/rig/live_rig.hpp"
#include "daemon/runs/fault_watch.hpp"
#include "daemon/storage/store.hpp"
#include "daemon/stream/hub.hpp"
#include "app/codec/runs.hpp"

namespace amb::daemon {

struct KindInfo {
  std::string name, schema, summary;
  bool needs_rig = false;
  bool daemon_kind = false;  ///< provided by ambd, not the codec registry
  /// The daemon's own kinds: run with the run's id (the codec's kinds run what prepare returned).
  std::function<nlohmann::json(const nlohmann::json& params, const codec::RunContext& ctx, std::int64_t run_id)> run;
  /// codec::RunKind::prepare: the one validation and decoding of the params.
  std::function<codec::PreparedRun(const nlohmann::json& params)> prepare = {};
};

/// 429: the run queue is full; Retry-After is the manager's estimate of
/// when a place frees up.
class QueueFull : public ApiError {
 public:
  QueueFull(int queued, int retry_after_s);
  [[nodiscard]] int retry_after_s() const noexcept { return retry_after_s_; }

 private:
  int retry_after_s_;
};

struct RunManagerOptions {
  int campaign_threads = 2;
  /// Runs waiting for a worker at most; the next start() throws QueueFull.
  int max_queued_runs = 16;
  /// Validation on an unfinished frf run's committed points needs this many.
  int min_partial_frf_points = 8;
  std::string version = AMB_VERSION;
  std::chrono::milliseconds heartbeat{100};
  std::chrono::milliseconds progress_interval{100};
  /// The simulated rig's truth: given to rig-time runs whose params have no
  /// "rig" (empty: none, the campaigns' nominal rig).
  nlohmann::json sim_rig = nlohmann::json::object();
};

class RunManager {
 public:
  RunManager(Store& store, StreamHub& hub, LiveRig* rig, RunManagerOptions options = {});
  ~RunManager();
  RunManager(const RunManager&) = delete;
  RunManager& operator=(const RunManager&) = delete;

  [[nodiscard]] const std::vector<KindInfo>& kinds() const noexcept { return kinds_; }
  [[nodiscard]] const KindInfo* find_kind(const std::string& name) const;

  /// Validates (schema api_run_start, the kind's schema and check on the
  /// inlined params), records the run as queued and dispatches it. Throws
  /// ApiError (422 bad body, 409 rig busy or a referenced run not usable,
  /// 429 QueueFull, 503 shutting down). Returns the run JSON.
  nlohmann::json start(const nlohmann::json& body);
  /// A new frf run continuing run `id` (interrupted, aborted or failed) from
  /// its committed points. Throws ApiError 404, 409 (not an frf run, not
  /// unfinished, already resumed, or its parameters would differ now), 429,
  /// 503. Returns the new run's JSON.
  nlohmann::json resume(std::int64_t id);
  /// Throws ApiError 404 / 409 (already finished).
  nlohmann::json abort(std::int64_t id);
  /// The run that owns the live rig, if any.
  [[nodiscard]] std::optional<std::int64_t> rig_run() const;
  /// Runs waiting for a worker.
  [[nodiscard]] int queued() const;

  /// Refuses new runs, aborts and records every active run as aborted,
  /// waits up to `grace` for the run threads. Returns true when all ended.
  bool shutdown(std::chrono::milliseconds grace);

 private:
  /// A request made ready to run (start, resume).
  struct Prepared {
    const KindInfo* kind = nullptr;
    nlohmann::json params;
    codec::PreparedRun run;  ///< the decoded request (codec kinds)
    Store::NewRun row;
    bool owns_rig = false;
  };
  struct Active {
    std::int64_t id = 0;
    const KindInfo* kind = nullptr;
    nlohmann::json params;
    codec::PreparedRun prepared;  ///< codec kinds: decoded and validated where the request entered
    bool owns_rig = false;
    bool in_queue = false;  // counted in queued_ (mutex_)
    std::shared_ptr<FaultWatch> fault_watch;  // rig-owning runs, while they run
    std::atomic<bool> abort{false};
    std::atomic<bool> finalized{false};
    std::atomic<bool> running{false};
    std::chrono::steady_clock::time_point started;
    std::mutex mutex;  // below
    double done = 0, total = 0;
    std::int64_t next_seq = 0;
    std::chrono::steady_clock::time_point last_progress_write{};
  };

  // One validation where a request enters (run_manager.cpp).
  Prepared prepare(const nlohmann::json& body);
  const KindInfo& kind_or_422(const std::string& name) const;
  void inline_references(const nlohmann::json& body, Prepared& p, nlohmann::json& provenance);
  void inline_measured_frf(std::int64_t frf_run_id, Prepared& p, nlohmann::json& provenance);
  nlohmann::json dispatch(Prepared p);
  void start_rig_thread(const std::shared_ptr<Active>& run);
  void refuse_if_resumed(std::int64_t id) const;
  [[nodiscard]] int retry_after_s() const;  // mutex_ held

  void execute(const std::shared_ptr<Active>& run);
  void run_function(const std::shared_ptr<Active>& run);
  /// The error of a rig-owning run the rig faulted under, if it did.
  std::optional<nlohmann::json> rig_fault_error(const Active& run) const;
  void leave_queue(Active& run);
  void finalize(Active& run, const std::string& state, const std::optional<nlohmann::json>& result,
                const std::optional<nlohmann::json>& error);
  void on_progress(Active& run, double done, double total);
  void on_point(Active& run, const nlohmann::json& row);
  void worker();
  void heartbeat_loop();
  void join_run_threads();
  nlohmann::json record_run(const nlohmann::json& params, const codec::RunContext& ctx, std::int64_t run_id);

  Store& store_;
  StreamHub& hub_;
  LiveRig* rig_;
  RunManagerOptions options_;
  std::vector<KindInfo> kinds_;

  mutable std::mutex mutex_;
  std::condition_variable cv_;            // workers: queue_ / stopping_
  std::condition_variable heartbeat_cv_;  // heartbeat thread: stopping_
  std::map<std::int64_t, std::shared_ptr<Active>> active_;
  std::deque<std::shared_ptr<Active>> queue_;
  int queued_ = 0;            // runs whose row still reads queued (in queue_ or just popped)
  double run_seconds_ = 1.0;  // moving average of a pool run's duration (Retry-After)
  std::shared_ptr<Active> rig_active_;
  std::atomic<int> threads_running_{0};
  std::vector<std::thread> workers_;
  std::thread rig_thread_, heartbeat_thread_;
  bool stopping_ = false;
};

}  // namespace amb::daemon
