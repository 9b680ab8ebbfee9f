// Controller activation on the running rig, off the HTTP handler pool.
//
// POST /controllers/{id}/activate only submits a job and answers 202 with
// its URL; one worker thread runs the checks (app::check_activation on the
// running RigProfile, at the current speed and over the speed range, with the
// loop's measured timing), offers an accepted controller to the loop, and
// confirms the swap by watching the loop's status on its own thread with a
// timeout. So no handler ever sleeps, polls or computes for an activation,
// and a burst of activation requests queues here (bounded: 429 beyond it)
// instead of occupying the handler threads that rig commands need.
//
// The profile is the one policy input that changes at run time: configured
// at start (ambd: simulated truth, --rig-model, or the nominal paper rig) and
// replaceable by a validated model (PUT /api/v1/rig/profile).
//
// Job states: queued -> checking -> refused | needs_override | offered ->
// active | not_taken (the loop did not take it in time: faulted, or
// superseded by a newer offer) | failed (the check could not be computed).
#pragma once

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

#include "app/activation.hpp"
#include "app/rig_profile.hpp"
#include "daemon/rig/event_log.hpp"
#include "daemon/rig/live_rig.hpp"

namespace amb::daemon {

struct ActivationOptions {
  app::ActivationPolicy policy{};
  std::size_t max_queued = 8;
  std::chrono::milliseconds confirm_timeout{1000};
  std::size_t keep_finished = 256;  ///< finished jobs kept for GET
};

class ActivationService {
 public:
  ActivationService(LiveRig& rig, EventLog* events, app::RigProfile profile, ActivationOptions options = {});
  ~ActivationService();
  ActivationService(const ActivationService&) = delete;
  ActivationService& operator=(const ActivationService&) = delete;

  /// Queues the check and swap of controller `controller_id` (its stored file
  /// and name). Returns the job (state "queued"). Throws ApiError 429 when
  /// the queue is full, ConfigError for a file that does not parse.
  /// `on_done` (optional) is called once with the finished job, on the
  /// service's thread.
  nlohmann::json submit(std::int64_t controller_id, const std::string& name, const nlohmann::json& file,
                        std::optional<std::string> override_reason,
                        std::function<void(const nlohmann::json& job)> on_done = {});
  [[nodiscard]] std::optional<nlohmann::json> job(std::int64_t id) const;

  [[nodiscard]] app::RigProfile profile() const;
  void set_profile(app::RigProfile p);
  void reset_profile();
  [[nodiscard]] nlohmann::json profile_json() const;

 private:
  struct Job {
    std::int64_t id = 0, controller_id = 0;
    std::string name, state = "queued";
    design::rotor::Controller controller;
    std::optional<std::string> override_reason;
    nlohmann::json report, error;
    std::string created_at, finished_at;
    std::function<void(const nlohmann::json&)> on_done;
  };
  void worker();
  void run(Job& job);
  void finish(Job& job, const std::string& state);
  [[nodiscard]] nlohmann::json job_json(const Job& j) const;
  void event(const std::string& kind, const std::string& severity, const Job& job, const std::string& cause,
             nlohmann::json detail);

  LiveRig& rig_;
  EventLog* events_;
  const app::RigProfile configured_;
  ActivationOptions options_;

  mutable std::mutex mutex_;
  std::condition_variable cv_;
  app::RigProfile profile_;
  std::map<std::int64_t, std::shared_ptr<Job>> jobs_;
  std::deque<std::shared_ptr<Job>> queue_;
  std::int64_t next_id_ = 1;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace amb::daemon
