#include "daemon/rig/activation_service.hpp"

#include "app/codec/design_commands.hpp"
#include "daemon/api/http_types.hpp"
#include "daemon/storage/database.hpp"
#include "rt/core/error.hpp"

namespace amb::daemon {

using nlohmann::json;

ActivationService::ActivationService(LiveRig& rig, EventLog* events, app::RigProfile profile,
                                     ActivationOptions options)
    : rig_(rig), events_(events), configured_(profile), options_(options), profile_(std::move(profile)),
      thread_([this] { worker(); }) {}

ActivationService::~ActivationService() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

json ActivationService::submit(std::int64_t controller_id, const std::string& name, const json& file,
                               std::optional<std::string> override_reason,
                               std::function<void(const json&)> on_done) {
  auto refuse_if_full = [this] {
    if (queue_.size() >= options_.max_queued)
      throw ApiError(429, "Too many activations",
                     std::to_string(queue_.size()) + " activations are waiting for their checks; try again shortly",
                     "", {{"retry_after_s", 1}});
  };
  {
    std::lock_guard lock(mutex_);
    refuse_if_full();  // before any parsing: a burst is refused cheaply
  }
  auto job = std::make_shared<Job>();
  job->on_done = std::move(on_done);
  job->controller_id = controller_id;
  job->name = name;
  job->controller = codec::controller_from_json(file, "/file");
  job->override_reason = std::move(override_reason);
  job->created_at = utc_now();
  {
    std::lock_guard lock(mutex_);
    refuse_if_full();
    job->id = next_id_++;
    jobs_[job->id] = job;
    queue_.push_back(job);
    while (jobs_.size() > options_.keep_finished + options_.max_queued + 1) {
      auto oldest = jobs_.begin();
      if (oldest->second->finished_at.empty()) break;
      jobs_.erase(oldest);
    }
  }
  cv_.notify_one();
  std::lock_guard lock(mutex_);
  return job_json(*job);
}

std::optional<json> ActivationService::job(std::int64_t id) const {
  std::lock_guard lock(mutex_);
  auto it = jobs_.find(id);
  if (it == jobs_.end()) return std::nullopt;
  return job_json(*it->second);
}

app::RigProfile ActivationService::profile() const {
  std::lock_guard lock(mutex_);
  return profile_;
}

void ActivationService::set_profile(app::RigProfile p) {
  const json summary = {{"name", p.name}, {"source", p.source}, {"kx_scale", p.kx_scale}, {"ki_scale", p.ki_scale},
                        {"computation_delay_samples", p.loop.computation_delay_samples}};
  {
    std::lock_guard lock(mutex_);
    profile_ = std::move(p);
  }
  if (events_ != nullptr) {
    Store::RigEvent e;
    e.kind = "profile";
    e.severity = "info";
    e.cause = summary.at("source").get<std::string>();
    e.speed_rpm = rig_.speed_rpm();
    e.detail = summary;
    events_->record(std::move(e));
  }
}

void ActivationService::reset_profile() { set_profile(configured_); }

json ActivationService::profile_json() const {
  std::lock_guard lock(mutex_);
  json j = app::to_json(profile_);
  j["configured_source"] = configured_.source;
  return j;
}

json ActivationService::job_json(const Job& j) const {
  json out = {{"id", j.id},
              {"controller_id", j.controller_id},
              {"controller", j.name},
              {"state", j.state},
              {"created_at", j.created_at},
              {"finished_at", j.finished_at.empty() ? json(nullptr) : json(j.finished_at)},
              {"override", j.override_reason ? json{{"reason", *j.override_reason}} : json(nullptr)},
              {"checks", j.report.is_null() ? json(nullptr) : j.report},
              {"error", j.error.is_null() ? json(nullptr) : j.error}};
  return out;
}

void ActivationService::event(const std::string& kind, const std::string& severity, const Job& job,
                              const std::string& cause, json detail) {
  if (events_ == nullptr) return;
  Store::RigEvent e;
  e.kind = kind;
  e.severity = severity;
  e.cause = cause;
  e.speed_rpm = rig_.speed_rpm();
  e.controller_id = job.controller_id;
  e.controller = job.name;
  detail["activation_id"] = job.id;
  e.detail = std::move(detail);
  events_->record(std::move(e));
}

void ActivationService::worker() {
  std::unique_lock lock(mutex_);
  for (;;) {
    cv_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
    if (stopping_) return;
    auto job = queue_.front();
    queue_.pop_front();
    job->state = "checking";
    lock.unlock();
    run(*job);
    if (job->on_done) {
      json done;
      {
        std::lock_guard g(mutex_);
        done = job_json(*job);
      }
      job->on_done(done);
      job->on_done = nullptr;
    }
    lock.lock();
  }
}

void ActivationService::finish(Job& job, const std::string& state) {
  std::lock_guard lock(mutex_);
  job.state = state;
  job.finished_at = utc_now();
}

void ActivationService::run(Job& job) {
  const auto id = static_cast<std::uint32_t>(job.controller_id);
  app::ActivationReport report;
  try {
    if (id == rig_.safe_controller_id()) {
      // The safe PID is what every trip hands over to anyway: going back to it
      // is never less safe than a fault. Its checks are reported, not judged.
      report = app::check_activation(profile(), job.controller, rig_.speed_rpm(), {}, options_.policy);
      report.decision = app::Decision::kAccept;
      report.reason = "safe_controller";
    } else {
      const auto [wake, compute] = rig_.timing_p999_s();
      const app::LoopTiming timing{rig_.deadline_paced(), wake, compute};
      report = app::check_activation(profile(), job.controller, rig_.speed_rpm(), timing, options_.policy,
                                     job.override_reason);
    }
  } catch (const std::exception& e) {
    job.error = {{"detail", e.what()}};
    event("activation_failed", "warning", job, "check_failed", {{"detail", e.what()}});
    finish(job, "failed");
    return;
  }
  const json checks = app::to_json(report);
  {
    std::lock_guard lock(mutex_);
    job.report = checks;
  }
  if (report.decision == app::Decision::kRefuse || report.decision == app::Decision::kNeedsOverride) {
    const bool refused = report.decision == app::Decision::kRefuse;
    event(refused ? "activation_refused" : "activation_needs_override", "warning", job, report.reason,
          {{"detail", report.detail}});
    finish(job, refused ? "refused" : "needs_override");
    return;
  }
  if (report.decision == app::Decision::kAcceptWithOverride)
    event("override", "warning", job, report.reason, {{"reason", *report.override_reason}, {"detail", report.detail}});
  try {
    rig_.offer(job.controller, id, job.name);
  } catch (const std::exception& e) {
    job.error = {{"detail", e.what()}};
    finish(job, "failed");
    return;
  }
  {
    std::lock_guard lock(mutex_);
    job.state = "offered";
  }
  // Confirmation on this thread, never on a handler: the loop takes the
  // controller at its next tick (100 us) unless a fault is latched.
  const auto deadline = std::chrono::steady_clock::now() + options_.confirm_timeout;
  while (rig_.active_controller_id() != id && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  if (rig_.active_controller_id() == id) {
    finish(job, "active");
  } else {
    job.error = {{"detail", "the loop did not take the controller (lifecycle " + rig_.lifecycle() +
                                "); it stays offered and takes over once the fault is cleared"}};
    finish(job, "not_taken");
  }
}

}  // namespace amb::daemon
