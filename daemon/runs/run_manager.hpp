// Runs: the long or rig-time work clients start with POST /api/v1/runs.
//
// The manager is generic over the codec's registry (codec::run_kinds()): it
// knows a kind only by its name, request schema, needs_rig flag and function,
// so kinds the numerical core adds (frf, runup, ...) are runnable the moment
// they are registered. It adds one kind of its own, `record`, which only the
// daemon can do: keep the live rig's telemetry as float32 sample chunks.
//
// Lifecycle: queued -> running -> completed | aborted | failed, and at start
// every run a dead daemon left queued or running becomes interrupted. Rig-time
// kinds run one at a time on their own thread (a second one is refused with
// 409 rather than queued, so nobody's rig time starts unattended); the others
// run on a pool of --campaign-threads workers.
//
// Crash safety: each point the run function emits is committed in its own
// transaction before the point event goes out, progress is written at most
// every 100 ms, and a rig-time run also commits a heartbeat event every
// 100 ms, so a kill -9 loses at most the point in flight.
//
// Abort: the flag is passed to the run function (RunContext::abort), and the
// run is recorded as aborted at once. The campaigns (frf, runup, paper) poll
// it between points and rig (the loop run) at every tick; design, validation
// and the model kinds only before they start: one that is already computing
// finishes in the background, its further points and its result are
// discarded, and a rig-time run keeps the rig until it returns.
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

#include "daemon/rig/live_rig.hpp"
#include "daemon/storage/store.hpp"
#include "daemon/stream/hub.hpp"
#include "rt/tools/codec/runs.hpp"

namespace amb::daemon {

struct KindInfo {
  std::string name, schema, summary;
  bool needs_rig = false;
  bool daemon_kind = false;  ///< provided by ambd, not the codec registry
  std::function<nlohmann::json(const nlohmann::json& params, const codec::RunContext& ctx, std::int64_t run_id)> run;
};

struct RunManagerOptions {
  int campaign_threads = 2;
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

  /// Validates (schema api_run_start, the kind's schema on the inlined
  /// params), records the run as queued and dispatches it. Throws ApiError
  /// (422 bad body, 409 rig busy, 503 shutting down). Returns the run JSON.
  nlohmann::json start(const nlohmann::json& body);
  /// Throws ApiError 404 / 409 (already finished).
  nlohmann::json abort(std::int64_t id);
  /// Is a rig-time run queued or running?
  [[nodiscard]] std::optional<std::int64_t> rig_run() const;

  /// Refuses new runs, aborts and records every active run as aborted,
  /// waits up to `grace` for the run threads. Returns true when all ended.
  bool shutdown(std::chrono::milliseconds grace);

 private:
  struct Active {
    std::int64_t id = 0;
    const KindInfo* kind = nullptr;
    nlohmann::json params;
    std::atomic<bool> abort{false};
    std::atomic<bool> finalized{false};
    std::atomic<bool> running{false};
    std::chrono::steady_clock::time_point started;
    std::mutex mutex;  // below
    double done = 0, total = 0;
    std::int64_t next_seq = 0;
    std::chrono::steady_clock::time_point last_progress_write{};
  };

  void execute(const std::shared_ptr<Active>& run);
  void finalize(Active& run, const std::string& state, const std::optional<nlohmann::json>& result,
                const std::optional<nlohmann::json>& error);
  void on_progress(Active& run, double done, double total);
  void on_point(Active& run, const nlohmann::json& row);
  void worker();
  void heartbeat_loop();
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
  std::shared_ptr<Active> rig_active_;
  std::atomic<int> threads_running_{0};
  std::vector<std::thread> workers_;
  std::thread rig_thread_, heartbeat_thread_;
  bool stopping_ = false;
};

}  // namespace amb::daemon
