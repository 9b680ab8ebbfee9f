// RunManager, what runs write: the run's final state and result, progress
// (with its ETA), committed points, heartbeats, and the rig fault that ends a
// rig-owning run. See run_manager.hpp; the request and the threads are
// run_manager.cpp, the `record` kind record_run.cpp.
#include <chrono>
#include <cmath>

#include "daemon/runs/run_manager.hpp"
#include "daemon/storage/sweep_samples.hpp"

namespace amb::daemon {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

std::optional<json> RunManager::rig_fault_error(const Active& run) const {
  if (!run.owns_rig || rig_ == nullptr || !run.fault_watch) return std::nullopt;
  const json st = rig_->state();
  double speed_rpm = 0;
  if (run.fault_watch->tripped()) {
    speed_rpm = run.fault_watch->speed_rpm();
  } else if (st.value("lifecycle", "") == "fault" && run.fault_watch->armed()) {
    // The loop faulted a moment ago; the watch's sample is still on its way.
    speed_rpm = st.value("speed_rpm", 0.0);
  } else {
    return std::nullopt;
  }
  const std::string cause = st.value("fault", "none") == "none" ? "fault" : st.value("fault", "fault");
  const auto rpm = static_cast<long>(std::lround(speed_rpm));
  return json{{"detail", "rig fault: " + cause + " at " + std::to_string(rpm) + " rpm"},
              {"type", "rig_fault"},
              {"cause", cause},
              {"speed_rpm", speed_rpm}};
}

void RunManager::finalize(Active& run, const std::string& state, const std::optional<json>& result,
                          const std::optional<json>& error) {
  if (run.finalized.exchange(true)) return;
  try {
    std::optional<std::int64_t> controller_id;
    if (state == "completed" && result && result->is_object() && result->value("format", "") == "amb-controller/1") {
      // design-* results are controller files: keep them as controllers too.
      const std::string name = result->value("name", run.kind->name) + " (run " + std::to_string(run.id) + ")";
      controller_id = store_.insert_controller(name, result->value("kind", "pid"), *result, run.id)
                          .at("id")
                          .get<std::int64_t>();
    }
    store_.set_run_finished(run.id, state, result, error, controller_id);
    json ev = {{"type", "run_state"}, {"run_id", run.id}, {"state", state}};
    if (error) ev["error"] = *error;
    if (controller_id) ev["controller_id"] = *controller_id;
    hub_.publish_event(std::move(ev));
  } catch (const StorageError&) {
    // The database is closed (shutdown): the run was recorded as aborted then.
  }
}

void RunManager::on_progress(Active& run, double done, double total) {
  if (run.finalized) return;
  std::unique_lock lock(run.mutex);
  run.done = done;
  run.total = total;
  const auto now = Clock::now();
  if (now - run.last_progress_write < options_.progress_interval && done < total) return;
  run.last_progress_write = now;
  const double elapsed = std::chrono::duration<double>(now - run.started).count();
  std::optional<double> eta;
  if (done > 0 && total > 0) eta = elapsed * (total - done) / done;
  lock.unlock();
  try {
    store_.set_run_progress(run.id, done, total, eta);
    store_.insert_event(run.id, "progress", {{"done", done}, {"total", total}, {"elapsed_s", elapsed}});
  } catch (const StorageError&) {
    return;
  }
  hub_.publish_event({{"type", "run_progress"},
                      {"run_id", run.id},
                      {"done", done},
                      {"total", total},
                      {"eta_s", eta ? json(*eta) : json(nullptr)}});
}

void RunManager::on_point(Active& run, const json& row) {
  if (run.finalized) return;  // aborted: later points are not part of the run
  if (run.kind != nullptr && run.kind->name == "sweep" && row.contains("sample_index")) {
    // One row per sample, keyed by its index: an imported results file read
    // again (a resubmitted Slurm task) adds nothing.
    if (insert_sweep_sample(store_.db(), run.id, row))
      hub_.publish_event({{"type", "run_point"}, {"run_id", run.id}, {"seq", row.at("sample_index")}, {"row", row}});
    return;
  }
  std::int64_t seq;
  {
    std::lock_guard lock(run.mutex);
    seq = run.next_seq++;
  }
  store_.insert_point(run.id, seq, row);  // its own transaction, before anyone hears of it
  hub_.publish_event({{"type", "run_point"}, {"run_id", run.id}, {"seq", seq}, {"row", row}});
}

void RunManager::heartbeat_loop() {
  for (;;) {
    std::vector<std::int64_t> running;
    std::shared_ptr<Active> rig_run;
    {
      std::unique_lock lock(mutex_);
      heartbeat_cv_.wait_for(lock, options_.heartbeat, [&] { return stopping_; });
      if (stopping_) return;
      for (const auto& [id, r] : active_)
        if (r->running && !r->finalized) running.push_back(id);
      rig_run = rig_active_;
    }
    try {
      store_.set_heartbeat(running);
      if (!rig_run || !rig_run->running || rig_run->finalized) continue;
      double done, total;
      {
        std::lock_guard lock(rig_run->mutex);
        done = rig_run->done;
        total = rig_run->total;
      }
      const double elapsed = std::chrono::duration<double>(Clock::now() - rig_run->started).count();
      store_.insert_event(rig_run->id, "heartbeat", {{"elapsed_s", elapsed}, {"done", done}, {"total", total}});
    } catch (const StorageError&) {
    }
  }
}

}  // namespace amb::daemon
