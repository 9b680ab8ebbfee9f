#include "daemon/runs/run_manager.hpp"

#include <unistd.h>

#include <cmath>

#include "daemon/api/http_types.hpp"
#include "daemon/api/limits.hpp"
#include "daemon/rig/live_driver.hpp"
#include "rt/core/error.hpp"
#include "rt/tools/codec/schema.hpp"

namespace amb::daemon {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {


/// Collects the live rig's decimated telemetry for a `record` run.
class RecorderSink final : public StreamSink {
 public:
  void on_telemetry(const TelemetrySample& s) override {
    std::lock_guard lock(mutex_);
    samples_.push_back(s);
  }
  void on_event(const std::shared_ptr<const json>&) override {}
  std::vector<TelemetrySample> take() {
    std::lock_guard lock(mutex_);
    std::vector<TelemetrySample> out;
    out.swap(samples_);
    return out;
  }

 private:
  std::mutex mutex_;
  std::vector<TelemetrySample> samples_;
};

const char* const kSampleChannels[] = {"t_s",      "speed_rpm", "amb1_x_um", "amb1_y_um", "disk_x_um", "disk_y_um",
                                       "amb2_x_um", "amb2_y_um", "i_ax_A",   "i_ay_A",    "i_bx_A",    "i_by_A"};
constexpr int kSampleChannelCount = 12;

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

}  // namespace

RunManager::RunManager(Store& store, StreamHub& hub, LiveRig* rig, RunManagerOptions options)
    : store_(store), hub_(hub), rig_(rig), options_(std::move(options)) {
  for (const auto& k : codec::run_kinds()) {
    KindInfo info{k.name, k.schema, k.summary, k.needs_rig, false, nullptr};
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
  shutdown(std::chrono::milliseconds(0));
  for (auto& w : workers_)
    if (w.joinable()) w.detach();
  if (rig_thread_.joinable()) rig_thread_.detach();
  if (heartbeat_thread_.joinable()) heartbeat_thread_.join();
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

json RunManager::start(const json& body) {
  codec::validate_schema("api_run_start", body);
  const std::string kind_name = body.at("kind").get<std::string>();
  const KindInfo* kind = find_kind(kind_name);
  if (kind == nullptr) {
    std::string names;
    for (const auto& k : kinds_) names += (names.empty() ? "" : ", ") + k.name;
    throw ApiError(422, "Unknown run kind", "unknown kind '" + kind_name + "'; known: " + names, "/kind");
  }
  json params = body.value("params", json::object());
  // On hardware, the frf and runup campaigns run live on the loop (the same
  // campaign code that runs on a private simulated rig in simulation); the
  // other rig-time kinds only simulate, and are refused rather than run while
  // the operator believes the rig is being measured.
  if (kind->needs_rig && !kind->daemon_kind && rig_ != nullptr && rig_->backend() != "sim") {
    if (kind_name == "frf" || kind_name == "runup") {
      if (params.contains("live") && !params.at("live").get<bool>())
        throw ApiError(422, "Invalid input", "on the '" + rig_->backend() + "' backend campaigns run live", "/params/live");
      params["live"] = true;
    } else {
      throw ApiError(409, "Not on hardware",
                     "run kind '" + kind_name + "' runs on a simulated rig only; this daemon drives the '" +
                         rig_->backend() + "' backend (frf and runup run live; 'record' records the rig)",
                     "/kind");
    }
  }
  const bool live = params.value("live", false);
  json provenance = {{"software", {{"name", "ambd"}, {"version", options_.version}}},
                     {"kind", kind_name},
                     {"host", hostname()},
                     {"rig", rig_ ? json{{"backend", rig_->backend()}, {"rt", rig_->policy()}} : json(nullptr)}};
  Store::NewRun nr;
  nr.kind = kind_name;
  nr.request = body;
  if (body.contains("controller_id")) {
    const auto id = body.at("controller_id").get<std::int64_t>();
    auto c = store_.controller(id);
    if (!c) throw ApiError(422, "Unknown controller", "no controller " + std::to_string(id), "/controller_id");
    params["controller"] = c->at("file");
    provenance["controller"] = {{"id", id}, {"hash", c->at("hash")}};
    nr.controller_id = id;
  }
  if (body.contains("model_id")) {
    const auto id = body.at("model_id").get<std::int64_t>();
    auto m = store_.model(id);
    if (!m) throw ApiError(422, "Unknown model", "no model " + std::to_string(id), "/model_id");
    params.erase("preset");  // the model replaces any preset
    params["rotor"] = m->at("rotor");
    provenance["model"] = {{"id", id}, {"hash", m->at("hash")}};
    nr.model_id = id;
  }
  if (body.contains("frf_run_id")) {
    const auto id = body.at("frf_run_id").get<std::int64_t>();
    auto r = store_.run(id);
    if (!r) throw ApiError(422, "Unknown run", "no run " + std::to_string(id), "/frf_run_id");
    auto text = store_.run_result(id);
    if (r->at("state") != "completed" || !text)
      throw ApiError(409, "Run not completed", "run " + std::to_string(id) + " is " + r->at("state").get<std::string>() +
                                                   "; its result is needed", "/frf_run_id");
    params["measured"] = json::parse(*text);
    provenance["frf_run"] = {{"id", id}, {"kind", r->at("kind")}, {"result_hash", hash_hex(*text)}};
    nr.frf_run_id = id;
  }
  // As the CLI does: a kind that takes a rotor gets the paper rig when the
  // request names no rotor, preset or plant.
  if (!params.contains("rotor") && !params.contains("preset") && !params.contains("plant") &&
      schema_has_property(kind->schema, "preset"))
    params["preset"] = "paper-rig";
  // Rig-time runs play the daemon's simulated rig unless they bring their own.
  if (kind->needs_rig && !live && !params.contains("rig") && !options_.sim_rig.empty() &&
      schema_has_property(kind->schema, "rig"))
    params["rig"] = options_.sim_rig;
  codec::validate_schema(kind->schema, params, "/params");
  if (kind->needs_rig) check_speed_limits(params, "/params", kRigSpeedLimitRpm);
  provenance["params_hash"] = hash_hex(params.dump());
  // What the run really got beyond its request: the rig it ran on.
  if (kind->needs_rig && provenance["rig"].is_object()) {
    provenance["rig"]["live"] = live;
    if (!live) provenance["rig"]["simulated"] = params.value("rig", json::object());
  }
  nr.provenance = provenance;

  auto run = std::make_shared<Active>();
  run->kind = kind;
  run->params = std::move(params);
  {
    std::unique_lock lock(mutex_);
    if (stopping_) throw ApiError(503, "Shutting down", "the daemon is stopping");
    if (kind->needs_rig && rig_active_)
      throw ApiError(409, "Rig busy", "rig-time run " + std::to_string(rig_active_->id) + " owns the rig", "",
                     {{"run_id", rig_active_->id}});
    run->id = store_.insert_run(nr);
    active_[run->id] = run;
    if (kind->needs_rig) {
      // rig_active_ is empty, so the previous rig thread is past its last use
      // of the rig and of mutex_: joining here cannot deadlock.
      if (rig_thread_.joinable()) rig_thread_.join();
      rig_active_ = run;
      if (rig_) rig_->set_owner(run->id);
      ++threads_running_;
      rig_thread_ = std::thread([this, run] {
        execute(run);
        if (rig_) rig_->set_owner(std::nullopt);
        {
          std::lock_guard l(mutex_);
          if (rig_active_ == run) rig_active_.reset();
          --threads_running_;
        }
      });
    } else {
      queue_.push_back(run);
      cv_.notify_one();
    }
  }
  hub_.publish_event({{"type", "run_state"}, {"run_id", run->id}, {"state", "queued"}, {"kind", kind_name}});
  return *store_.run(run->id);
}

json RunManager::abort(std::int64_t id) {
  std::shared_ptr<Active> run;
  {
    std::lock_guard lock(mutex_);
    auto it = active_.find(id);
    if (it != active_.end()) run = it->second;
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
    execute(run);
    --threads_running_;
  }
}

void RunManager::execute(const std::shared_ptr<Active>& run) {
  if (run->abort || run->finalized) {
    std::lock_guard lock(mutex_);
    active_.erase(run->id);
    return;
  }
  try {
    run->started = Clock::now();
    run->running = true;
    store_.set_run_started(run->id);
    hub_.publish_event({{"type", "run_state"}, {"run_id", run->id}, {"state", "running"}});
    codec::RunContext ctx;
    ctx.progress = [this, r = run.get()](double done, double total) { on_progress(*r, done, total); };
    ctx.point = [this, r = run.get()](const json& row) { on_point(*r, row); };
    ctx.abort = &run->abort;
    // A live campaign drives the daemon's own loop (tap + commands) for as
    // long as the run function runs; the driver switches its excitation off.
    std::unique_ptr<LiveRigDriver> live;
    if (run->params.is_object() && run->params.value("live", false) && rig_ != nullptr) {
      live = std::make_unique<LiveRigDriver>(*rig_);
      ctx.rig = live.get();
    }
    json result = run->kind->run(run->params, ctx, run->id);
    live.reset();
    if (run->abort) throw codec::RunAborted();
    on_progress(*run, run->total > 0 ? run->total : 1, run->total > 0 ? run->total : 1);
    finalize(*run, "completed", std::move(result), std::nullopt);
  } catch (const codec::RunAborted&) {
    finalize(*run, "aborted", std::nullopt, json{{"detail", "aborted"}});
  } catch (const ConfigError& e) {
    finalize(*run, "failed", std::nullopt, json{{"detail", e.detail()}, {"pointer", e.field()}, {"type", "config"}});
  } catch (const NumericError& e) {
    finalize(*run, "failed", std::nullopt, json{{"detail", e.what()}, {"type", "numeric"}});
  } catch (const campaign::RigFault& e) {
    finalize(*run, "failed", std::nullopt, json{{"detail", e.what()}, {"type", "rig_fault"}});
  } catch (const std::exception& e) {
    finalize(*run, "failed", std::nullopt, json{{"detail", e.what()}, {"type", "internal"}});
  }
  std::lock_guard lock(mutex_);
  active_.erase(run->id);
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
    std::shared_ptr<Active> run;
    {
      std::unique_lock lock(mutex_);
      heartbeat_cv_.wait_for(lock, options_.heartbeat, [&] { return stopping_; });
      if (stopping_) return;
      run = rig_active_;
    }
    if (!run || !run->running || run->finalized) continue;
    double done, total;
    {
      std::lock_guard lock(run->mutex);
      done = run->done;
      total = run->total;
    }
    try {
      const double elapsed = std::chrono::duration<double>(Clock::now() - run->started).count();
      store_.insert_event(run->id, "heartbeat", {{"elapsed_s", elapsed}, {"done", done}, {"total", total}});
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
      queue_.clear();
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
  if (all) {
    for (auto& w : workers_)
      if (w.joinable()) w.join();
    if (rig_thread_.joinable()) rig_thread_.join();
  }
  return all;
}

json RunManager::record_run(const json& params, const codec::RunContext& ctx, std::int64_t run_id) {
  const double seconds = params.value("seconds", 1.0);
  const double rate_hz = params.value("rate_hz", 100.0);
  const double chunk_s = params.value("chunk_s", 0.1);
  auto sink = std::make_shared<RecorderSink>();
  sink->telemetry_hz = rate_hz;
  hub_.add(sink);
  const auto t0 = Clock::now();
  std::int64_t chunk = 0, samples = 0;
  std::optional<double> first_t;
  double max_abs_um[3] = {0, 0, 0};
  auto flush = [&] {
    auto got = sink->take();
    if (got.empty()) return;
    const double c0 = got.front().t_s;
    if (!first_t) first_t = c0;
    std::vector<float> data;
    data.reserve(got.size() * kSampleChannelCount);
    double chunk_max[3] = {0, 0, 0};
    for (const auto& s : got) {
      data.push_back(static_cast<float>(s.t_s - c0));
      data.push_back(static_cast<float>(s.speed_rad_s * 60.0 / (2 * 3.14159265358979323846)));
      for (std::size_t c = 0; c < 6; ++c) {
        data.push_back(static_cast<float>(s.monitored_m[c] * 1e6));
        chunk_max[c / 2] = std::max(chunk_max[c / 2], std::abs(s.monitored_m[c]) * 1e6);
      }
      for (std::size_t c = 0; c < 4; ++c) data.push_back(static_cast<float>(s.current_A[c]));
    }
    store_.insert_sample_chunk(run_id, chunk, kSampleChannelCount, static_cast<int>(got.size()), c0, data);
    for (int p = 0; p < 3; ++p) max_abs_um[p] = std::max(max_abs_um[p], chunk_max[p]);
    ctx.emit({{"chunk", chunk},
              {"t0_s", c0},
              {"samples", got.size()},
              {"max_abs_um", {{"amb1", chunk_max[0]}, {"disk", chunk_max[1]}, {"amb2", chunk_max[2]}}}});
    ++chunk;
    samples += static_cast<std::int64_t>(got.size());
  };
  for (;;) {
    const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
    ctx.report(std::min(elapsed, seconds), seconds);
    if (elapsed >= seconds) break;
    ctx.check_abort();
    std::this_thread::sleep_for(std::chrono::duration<double>(std::min(chunk_s, seconds - elapsed)));
    flush();
  }
  sink->telemetry_hz = 0.0;
  flush();
  json channels = json::array();
  for (const char* c : kSampleChannels) channels.push_back(c);
  return {{"seconds", seconds},     {"rate_hz", rate_hz},      {"chunks", chunk},
          {"samples", samples},     {"channels", channels},    {"first_t_s", first_t ? json(*first_t) : json(nullptr)},
          {"max_abs_um", {{"amb1", max_abs_um[0]}, {"disk", max_abs_um[1]}, {"amb2", max_abs_um[2]}}}};
}

}  // namespace amb::daemon
