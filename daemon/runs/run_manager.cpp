// RunManager: dispatch, the threads runs run on, and the run records they
// write. See run_manager.hpp; the request side is run_request.cpp, the
// `record` kind record_run.cpp.
#include "daemon/runs/run_manager.hpp"

#include <algorithm>
#include <cmath>

#include "daemon/rig/live_driver.hpp"
#include "rt/core/error.hpp"

namespace amb::daemon {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

RunManager::RunManager(Store& store, StreamHub& hub, LiveRig* rig, RunManagerOptions options)
    : store_(store), hub_(hub), rig_(rig), options_(std::move(options)) {
  for (const auto& k : codec::run_kinds()) {
    KindInfo info{k.name, k.schema, k.summary, k.needs_rig, false, nullptr, k.check};
    const codec::RunKind* kp = &k;
    info.run = [kp](const json& params, const codec::RunContext& ctx, std::int64_t) { return kp->run(params, ctx); };
    kinds_.push_back(std::move(info));
  }
  if (rig_ != nullptr && codec::find_run_kind("record") == nullptr) {
    kinds_.push_back({"record", "api_record_request",
                      "keep the live rig's telemetry as float32 sample chunks (GET /runs/{id}/samples)", true, true,
                      [this](const json& p, const codec::RunContext& ctx, std::int64_t id) {
                        return record_run(p, ctx, id);
                      }});
  }
  const int n = std::max(1, options_.campaign_threads);
  for (int i = 0; i < n; ++i) workers_.emplace_back([this] { worker(); });
  heartbeat_thread_ = std::thread([this] { heartbeat_loop(); });
}

RunManager::~RunManager() {
  // Every thread started here captures `this`: join them all, however long
  // a run function that does not poll its abort flag still computes.
  shutdown(std::chrono::milliseconds(0));
  join_run_threads();
  if (heartbeat_thread_.joinable()) heartbeat_thread_.join();
}

void RunManager::join_run_threads() {
  for (auto& w : workers_)
    if (w.joinable()) w.join();
  // After stopping_ no rig thread starts; take it out under the lock (the
  // thread itself takes mutex_ last thing) and join it outside.
  std::thread rig_thread;
  {
    std::lock_guard lock(mutex_);
    rig_thread.swap(rig_thread_);
  }
  if (rig_thread.joinable()) rig_thread.join();
}

const KindInfo* RunManager::find_kind(const std::string& name) const {
  for (const auto& k : kinds_)
    if (k.name == name) return &k;
  return nullptr;
}

std::optional<std::int64_t> RunManager::rig_run() const {
  std::lock_guard lock(mutex_);
  if (rig_active_) return rig_active_->id;
  return std::nullopt;
}

int RunManager::queued() const {
  std::lock_guard lock(mutex_);
  return queued_;
}

int RunManager::retry_after_s() const {
  const double workers = static_cast<double>(std::max<std::size_t>(1, workers_.size()));
  const double s = std::ceil(run_seconds_ * static_cast<double>(queued_ + 1) / workers);
  return static_cast<int>(std::clamp(s, 1.0, 60.0));
}

void RunManager::refuse_if_resumed(std::int64_t id) const {
  const auto r = store_.run(id);
  if (r && r->contains("resumed_by_run_id"))
    throw ApiError(409, "Already resumed",
                   "run " + std::to_string(id) + " was resumed by run " + r->at("resumed_by_run_id").dump() +
                       "; resume that one if it did not finish (it holds these points and its own)",
                   "", {{"resumed_by_run_id", r->at("resumed_by_run_id")}});
}

json RunManager::dispatch(Prepared p) {
  auto run = std::make_shared<Active>();
  run->kind = p.kind;
  run->params = std::move(p.params);
  run->owns_rig = p.owns_rig;
  {
    std::unique_lock lock(mutex_);
    if (stopping_) throw ApiError(503, "Shutting down", "the daemon is stopping");
    if (run->owns_rig && rig_active_)
      throw ApiError(409, "Rig busy", "run " + std::to_string(rig_active_->id) + " owns the live rig", "",
                     {{"run_id", rig_active_->id}});
    if (!run->owns_rig && queued_ >= options_.max_queued_runs) throw QueueFull(queued_, retry_after_s());
    if (p.row.resumed_from_run_id) refuse_if_resumed(*p.row.resumed_from_run_id);
    run->id = store_.insert_run(p.row);
    active_[run->id] = run;
    if (run->owns_rig) {
      start_rig_thread(run);
    } else {
      run->in_queue = true;
      ++queued_;
      queue_.push_back(run);
      cv_.notify_one();
    }
  }
  hub_.publish_event({{"type", "run_state"}, {"run_id", run->id}, {"state", "queued"}, {"kind", run->kind->name}});
  return *store_.run(run->id);
}

void RunManager::start_rig_thread(const std::shared_ptr<Active>& run) {
  // mutex_ is held and rig_active_ is empty, so the previous rig thread is
  // past its last use of the rig and of mutex_: joining here cannot deadlock.
  if (rig_thread_.joinable()) rig_thread_.join();
  rig_active_ = run;
  if (rig_) rig_->set_owner(run->id);
  ++threads_running_;
  rig_thread_ = std::thread([this, run] {
    execute(run);
    if (rig_) rig_->set_owner(std::nullopt);
    std::lock_guard l(mutex_);
    if (rig_active_ == run) rig_active_.reset();
    --threads_running_;
  });
}

json RunManager::abort(std::int64_t id) {
  std::shared_ptr<Active> run;
  {
    std::lock_guard lock(mutex_);
    auto it = active_.find(id);
    if (it != active_.end()) run = it->second;
    if (run && run->in_queue) {
      // Not started: it leaves the queue now rather than when a worker frees.
      queue_.erase(std::remove(queue_.begin(), queue_.end(), run), queue_.end());
      run->in_queue = false;
      --queued_;
      active_.erase(it);
    }
  }
  if (!run || run->finalized) {
    auto r = store_.run(id);
    if (!r) throw ApiError(404, "Not found", "no run " + std::to_string(id));
    throw ApiError(409, "Run finished", "run " + std::to_string(id) + " is already " + r->at("state").get<std::string>(),
                   "", {{"state", r->at("state")}});
  }
  run->abort = true;
  finalize(*run, "aborted", std::nullopt, json{{"detail", "aborted by request"}});
  return *store_.run(id);
}

void RunManager::worker() {
  for (;;) {
    std::shared_ptr<Active> run;
    {
      std::unique_lock lock(mutex_);
      cv_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
      if (stopping_) return;
      run = queue_.front();
      queue_.pop_front();
      ++threads_running_;
    }
    const auto t0 = Clock::now();
    execute(run);
    std::lock_guard lock(mutex_);
    run_seconds_ = 0.8 * run_seconds_ + 0.2 * std::chrono::duration<double>(Clock::now() - t0).count();
    --threads_running_;
  }
}

void RunManager::leave_queue(Active& run) {
  std::lock_guard lock(mutex_);
  if (!run.in_queue) return;
  run.in_queue = false;
  --queued_;
}

void RunManager::execute(const std::shared_ptr<Active>& run) {
  if (!run->abort && !run->finalized) {
    try {
      run_function(run);
    } catch (const codec::RunAborted&) {
      const auto fault = rig_fault_error(*run);
      finalize(*run, fault ? "failed" : "aborted", std::nullopt, fault ? *fault : json{{"detail", "aborted"}});
    } catch (const ConfigError& e) {
      finalize(*run, "failed", std::nullopt, json{{"detail", e.detail()}, {"pointer", e.field()}, {"type", "config"}});
    } catch (const NumericError& e) {
      finalize(*run, "failed", std::nullopt, json{{"detail", e.what()}, {"type", "numeric"}});
    } catch (const campaign::RigFault& e) {
      finalize(*run, "failed", std::nullopt, rig_fault_error(*run).value_or(json{{"detail", e.what()}, {"type", "rig_fault"}}));
    } catch (const std::exception& e) {
      finalize(*run, "failed", std::nullopt, json{{"detail", e.what()}, {"type", "internal"}});
    }
  }
  leave_queue(*run);
  run->fault_watch.reset();
  std::lock_guard lock(mutex_);
  active_.erase(run->id);
}

void RunManager::run_function(const std::shared_ptr<Active>& shared) {
  Active& run = *shared;
  run.started = Clock::now();
  run.running = true;
  store_.set_run_started(run.id);
  leave_queue(run);
  hub_.publish_event({{"type", "run_state"}, {"run_id", run.id}, {"state", "running"}});
  codec::RunContext ctx;
  ctx.progress = [this, r = &run](double done, double total) { on_progress(*r, done, total); };
  ctx.point = [this, r = &run](const json& row) { on_point(*r, row); };
  ctx.abort = &run.abort;
  if (run.owns_rig && rig_ != nullptr) {
    // The watch's flag is the run's abort flag, and keeps the run alive (aliasing).
    run.fault_watch = std::make_shared<FaultWatch>(rig_->lifecycle() == "fault",
                                                   std::shared_ptr<std::atomic<bool>>(shared, &run.abort));
    hub_.add(run.fault_watch);
  }
  // A live campaign drives the daemon's own loop (tap + commands) for as
  // long as the run function runs; the driver switches its excitation off.
  std::unique_ptr<LiveRigDriver> live;
  if (run.params.is_object() && run.params.value("live", false) && rig_ != nullptr) {
    live = std::make_unique<LiveRigDriver>(*rig_);
    ctx.rig = live.get();
  }
  json result = run.kind->run(run.params, ctx, run.id);
  live.reset();
  if (auto fault = rig_fault_error(run)) {
    finalize(run, "failed", std::nullopt, *fault);
    return;
  }
  if (run.abort) throw codec::RunAborted();
  on_progress(run, run.total > 0 ? run.total : 1, run.total > 0 ? run.total : 1);
  finalize(run, "completed", std::move(result), std::nullopt);
}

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

bool RunManager::shutdown(std::chrono::milliseconds grace) {
  std::vector<std::shared_ptr<Active>> runs;
  {
    std::lock_guard lock(mutex_);
    if (!stopping_) {
      stopping_ = true;
      for (auto& [id, r] : active_) runs.push_back(r);
      for (auto& r : queue_) r->in_queue = false;
      queue_.clear();
      queued_ = 0;
    }
    cv_.notify_all();
    heartbeat_cv_.notify_all();
  }
  for (auto& r : runs) {
    r->abort = true;
    finalize(*r, "aborted", std::nullopt, json{{"detail", "daemon shutdown"}});
  }
  const auto deadline = Clock::now() + grace;
  while (threads_running_.load() > 0 && Clock::now() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const bool all = threads_running_.load() == 0;
  if (all) join_run_threads();
  return all;
}

}  // namespace amb::daemon
