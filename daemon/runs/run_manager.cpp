// RunManager: where a request enters -- the one validation of a run request
// (start, resume), the references it names inlined into its params, the
// provenance of what the run really got -- then dispatch and the threads
// runs run on. See run_manager.hpp; what runs write is run_records.cpp, the
// `record` kind record_run.cpp.
#include "daemon/runs/run_manager.hpp"

#include "daemon/storage/run_spectra.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>

#include "daemon/rig/live_driver.hpp"
#include "app/codec/campaign_config.hpp"
#include "app/codec/frf_json.hpp"
#include "app/codec/schema.hpp"
#include "daemon/api/limits.hpp"
#include "rt/core/error.hpp"

namespace amb::daemon {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

bool schema_has_property(const std::string& schema, const std::string& property) {
  try {
    const json s = json::parse(codec::schema_text(schema));
    return s.contains("properties") && s.at("properties").contains(property);
  } catch (const std::exception&) {
    return false;
  }
}

std::string hostname() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

/// Runs `check` on the params, its pointers under /params.
void checked_params(const std::function<void()>& check) {
  try {
    check();
  } catch (const ConfigError& e) {
    throw ConfigError("/params" + e.field(), e.detail());
  }
}

/// The measured FRF from an unfinished frf run's committed rows (index
/// order, each index once), marked partial.
json partial_frf(std::vector<json> rows, std::int64_t run_id, const json& run) {
  std::map<std::int64_t, json> by_index;
  for (auto& r : rows) by_index.emplace(r.at("index").get<std::int64_t>(), std::move(r));
  json m = {{"frequencies_hz", json::array()}, {"G_re", json::array()}, {"G_im", json::array()},
            {"coherence", json::array()}, {"std_error", json::array()}};
  for (auto& [i, r] : by_index) {
    m["frequencies_hz"].push_back(r.at("frequency_hz"));
    for (const char* k : {"G_re", "G_im", "coherence", "std_error"}) m[k].push_back(r.at(k));
  }
  m["partial"] = {{"frf_run_id", run_id},
                  {"state", run.at("state")},
                  {"planned_points", run.at("progress").at("total")},
                  {"max_frequency_hz", m["frequencies_hz"].empty() ? json(nullptr) : m["frequencies_hz"].back()}};
  return m;
}

}  // namespace

QueueFull::QueueFull(int queued, int retry_after_s)
    : ApiError(429, "Run queue full",
               std::to_string(queued) + " runs are waiting for a worker, the most this daemon queues; retry in about " +
                   std::to_string(retry_after_s) + " s",
               "", {{"queued", queued}, {"retry_after_s", retry_after_s}}),
      retry_after_s_(retry_after_s) {}

json RunManager::start(const json& body) { return dispatch(prepare(body)); }

const KindInfo& RunManager::kind_or_422(const std::string& name) const {
  if (const KindInfo* k = find_kind(name)) return *k;
  std::string names;
  for (const auto& k : kinds_) names += (names.empty() ? "" : ", ") + k.name;
  throw ApiError(422, "Unknown run kind", "unknown kind '" + name + "'; known: " + names, "/kind");
}

RunManager::Prepared RunManager::prepare(const json& body) {
  codec::validate_schema("api_run_start", body);
  Prepared p;
  const std::string kind_name = body.at("kind").get<std::string>();
  p.kind = &kind_or_422(kind_name);
  const KindInfo& kind = *p.kind;
  p.params = body.value("params", json::object());
  // On hardware, the frf and runup campaigns run live on the loop (the same
  // campaign code that runs on a private simulated rig in simulation); the
  // other rig-time kinds only simulate, and are refused rather than run while
  // the operator believes the rig is being measured.
  if (kind.needs_rig && !kind.daemon_kind && rig_ != nullptr && rig_->backend() != "sim") {
    if (kind_name == "frf" || kind_name == "runup") {
      if (p.params.contains("live") && !p.params.at("live").get<bool>())
        throw ApiError(422, "Invalid input", "on the '" + rig_->backend() + "' backend campaigns run live", "/params/live");
      p.params["live"] = true;
    } else {
      throw ApiError(409, "Not on hardware",
                     "run kind '" + kind_name + "' runs on a simulated rig only; this daemon drives the '" +
                         rig_->backend() + "' backend (frf and runup run live; 'record' records the rig)",
                     "/kind");
    }
  }
  const bool live = p.params.value("live", false);
  json provenance = {{"software", {{"name", "ambd"}, {"version", options_.version}}},
                     {"kind", kind_name},
                     {"host", hostname()},
                     {"rig", rig_ ? json{{"backend", rig_->backend()}, {"rt", rig_->policy()}} : json(nullptr)}};
  p.row.kind = kind_name;
  p.row.request = body;
  inline_references(body, p, provenance);
  // As the CLI does: a kind that takes a rotor gets the paper rig when the
  // request names no rotor, preset or plant.
  if (!p.params.contains("rotor") && !p.params.contains("preset") && !p.params.contains("plant") &&
      schema_has_property(kind.schema, "preset"))
    p.params["preset"] = "paper-rig";
  // Rig-time runs play the daemon's simulated rig unless they bring their own.
  if (kind.needs_rig && !live && !p.params.contains("rig") && !options_.sim_rig.empty() &&
      schema_has_property(kind.schema, "rig"))
    p.params["rig"] = options_.sim_rig;
  // The one validation of the params: the kind decodes them (schema, then
  // the checks across fields) into the run a worker will run as it is.
  if (kind.prepare) checked_params([&] { p.run = kind.prepare(p.params); });
  else codec::validate_schema(kind.schema, p.params, "/params");
  if (kind.needs_rig) check_speed_limits(p.params, "/params", kRigSpeedLimitRpm);
  provenance["params_hash"] = hash_hex(p.params.dump());
  // What the run really got beyond its request: the rig it ran on.
  if (kind.needs_rig && provenance["rig"].is_object()) {
    provenance["rig"]["live"] = live;
    if (!live) provenance["rig"]["simulated"] = p.params.value("rig", json::object());
  }
  p.row.provenance = provenance;
  p.owns_rig = kind.needs_rig && (kind.daemon_kind || live);
  return p;
}

void RunManager::inline_references(const json& body, Prepared& p, json& provenance) {
  if (body.contains("controller_id")) {
    const auto id = body.at("controller_id").get<std::int64_t>();
    auto c = store_.controller(id);
    if (!c) throw ApiError(422, "Unknown controller", "no controller " + std::to_string(id), "/controller_id");
    p.params["controller"] = c->at("file");
    provenance["controller"] = {{"id", id}, {"hash", c->at("hash")}};
    p.row.controller_id = id;
  }
  if (body.contains("model_id")) {
    const auto id = body.at("model_id").get<std::int64_t>();
    auto m = store_.model(id);
    if (!m) throw ApiError(422, "Unknown model", "no model " + std::to_string(id), "/model_id");
    p.params.erase("preset");  // the model replaces any preset
    p.params["rotor"] = m->at("rotor");
    provenance["model"] = {{"id", id}, {"hash", m->at("hash")}};
    p.row.model_id = id;
  }
  if (body.contains("frf_run_id")) inline_measured_frf(body.at("frf_run_id").get<std::int64_t>(), p, provenance);
}

void RunManager::inline_measured_frf(std::int64_t id, Prepared& p, json& provenance) {
  auto r = store_.run(id);
  if (!r) throw ApiError(422, "Unknown run", "no run " + std::to_string(id), "/frf_run_id");
  const std::string state = r->at("state").get<std::string>();
  const bool unfinished_frf = r->at("kind") == "frf" && (state == "interrupted" || state == "aborted");
  if (unfinished_frf) {
    // An FRF that stopped early is still a measurement at the points it
    // committed: the low-frequency end of the grid, enough to fit on.
    auto rows = store_.all_points(id);
    const auto n = static_cast<int>(rows.size());
    if (n < options_.min_partial_frf_points)
      throw ApiError(409, "Too few FRF points",
                     "run " + std::to_string(id) + " is " + state + " with " + std::to_string(n) +
                         " committed points; a validation on a partial FRF needs at least " +
                         std::to_string(options_.min_partial_frf_points),
                     "/frf_run_id",
                     {{"state", state}, {"points", n}, {"min_points", options_.min_partial_frf_points}});
    p.params["measured"] = partial_frf(std::move(rows), id, *r);
    provenance["frf_run"] = {{"id", id}, {"kind", r->at("kind")}, {"state", state}, {"points", n},
                             {"points_hash", hash_hex(p.params["measured"].dump())}};
  } else {
    auto text = store_.run_result(id);
    if (state != "completed" || !text)
      throw ApiError(409, "Run not completed",
                     "run " + std::to_string(id) + " is " + state +
                         "; its result is needed (or, for an interrupted or aborted frf run, its committed points)",
                     "/frf_run_id", {{"state", state}});
    p.params["measured"] = json::parse(*text);
    provenance["frf_run"] = {{"id", id}, {"kind", r->at("kind")}, {"result_hash", hash_hex(*text)}};
  }
  p.row.frf_run_id = id;
}

json RunManager::resume(std::int64_t id) {
  auto old = store_.run(id);
  if (!old) throw ApiError(404, "Not found", "no run " + std::to_string(id));
  const std::string state = old->at("state").get<std::string>();
  if (old->at("kind") != "frf")
    throw ApiError(409, "Not resumable", "only frf campaigns resume; run " + std::to_string(id) + " is a " +
                                             old->at("kind").get<std::string>() + " run", "", {{"kind", old->at("kind")}});
  if (state != "interrupted" && state != "aborted" && state != "failed")
    throw ApiError(409, "Not resumable",
                   "run " + std::to_string(id) + " is " + state + "; only an interrupted, aborted or failed run resumes",
                   "", {{"state", state}});
  refuse_if_resumed(id);
  Prepared p = prepare(store_.run_request(id).value_or(json::object()));
  const json was = old->at("provenance").value("params_hash", json()), now = p.row.provenance.at("params_hash");
  if (was != now)
    throw ApiError(409, "Campaign changed",
                   "run " + std::to_string(id) + " was started with parameters this daemon would not give it now (its "
                   "simulated rig, controller or model differ): its points belong to another campaign",
                   "", {{"params_hash", was}, {"params_hash_now", now}});
  auto rows = store_.all_points(id);
  const auto kept = rows.size();
  p.params["resume"] = {{"points", std::move(rows)}};
  // The resumed request is a new document (its kept points): decoded anew.
  checked_params([&] {
    p.run = p.kind->prepare(p.params);
    (void)codec::resumed_frf_rows(p.params, codec::frf_config(p.params));
  });
  p.row.resumed_from_run_id = id;
  p.row.provenance["resumed_from"] = {{"run_id", id}, {"state", state}, {"points_kept", kept}};
  return dispatch(std::move(p));
}


RunManager::RunManager(Store& store, StreamHub& hub, LiveRig* rig, RunManagerOptions options)
    : store_(store), hub_(hub), rig_(rig), options_(std::move(options)) {
  for (const auto& k : codec::run_kinds()) {
    kinds_.push_back({k.name, k.schema, k.summary, k.needs_rig, false, nullptr, k.prepare});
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
  run->prepared = std::move(p.run);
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
  ctx.blob = [this, r = &run](const json& meta, const std::vector<float>& data) {
    if (!r->finalized) insert_spectrum(store_.db(), r->id, meta, data);
  };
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
  json result = run.prepared ? run.prepared(ctx) : run.kind->run(run.params, ctx, run.id);
  live.reset();
  if (auto fault = rig_fault_error(run)) {
    finalize(run, "failed", std::nullopt, *fault);
    return;
  }
  if (run.abort) throw codec::RunAborted();
  on_progress(run, run.total > 0 ? run.total : 1, run.total > 0 ? run.total : 1);
  finalize(run, "completed", std::move(result), std::nullopt);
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
