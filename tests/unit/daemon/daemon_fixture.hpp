// A whole daemon minus the sockets, for handler tests: a temporary SQLite
// file, the stream hub, the live rig (simulated paper rig, real-time loop,
// SCHED_OTHER and no mlockall so tests do not disturb the machine), the run
// manager and the router. Requests are built by hand and answered by
// Router::handle, exactly what the HTTP layer calls.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <future>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "daemon/api/router.hpp"
#include "app/codec/design_commands.hpp"

namespace amb::daemon::test {

inline std::string temp_db_path(const std::string& tag) {
  static int n = 0;
  const auto p = std::filesystem::temp_directory_path() /
                 ("ambd_" + tag + "_" + std::to_string(::getpid()) + "_" + std::to_string(n++) + ".sqlite");
  std::filesystem::remove(p);
  std::filesystem::remove(p.string() + "-wal");
  std::filesystem::remove(p.string() + "-shm");
  return p.string();
}

struct DaemonFixture {
  /// `run_options`: the run manager's; `rig_setup` may change the live rig's
  /// options (its truth, unbalance) before it starts.
  explicit DaemonFixture(bool auth = false, const std::string& db = temp_db_path("unit"),
                         RunManagerOptions run_options = {},
                         const std::function<void(LiveRigOptions&)>& rig_setup = {})
      : store(db) {
    LiveRigOptions ro;
    ro.policy.fifo = false;
    ro.policy.lock_memory = false;
    // SCHED_OTHER on a shared 2-core machine overruns in bursts; the tests
    // are about the daemon, not about this machine's latency.
    ro.watchdog_overruns = 100000;
    events = std::make_unique<EventLog>(store, hub);
    if (rig_setup) rig_setup(ro);
    rig = std::make_unique<LiveRig>(ro, hub);
    rig->set_event_log(events.get());
    nlohmann::json file = codec::run_design_command("design-pid", nlohmann::json{{"preset", "paper-rig"}});
    const auto safe = store.insert_controller("PID (paper rig, safe)", "pid", file, std::nullopt);
    safe_id = safe.at("id").get<std::int64_t>();
    rig->start(codec::controller_from_json(file), static_cast<std::uint32_t>(safe_id), "PID (paper rig, safe)");
    runs = std::make_unique<RunManager>(store, hub, rig.get(), std::move(run_options));
    ServiceOptions so;
    so.auth_required = auth;
    so.web_dir = AMB_SOURCE_DIR "/web";
    activation = std::make_unique<ActivationService>(*rig, events.get(), app::paper_rig_profile());
    services = std::make_unique<Services>(Services{store, *runs, *rig, hub, so, events.get(), activation.get()});
  }
  ~DaemonFixture() {
    activation.reset();
    runs->shutdown(std::chrono::seconds(10));
    rig->stop();
    events->flush();
  }

  Response call(const std::string& method, const std::string& target, const std::string& body = "",
                std::map<std::string, std::string> headers = {}) {
    Request r;
    r.method = method;
    r.target = target;
    split_target(target, r.path, r.query);
    r.headers = std::move(headers);
    r.body = body;
    // Every POST says application/json, also without a body (as every client in the repo does).
    if ((method == "POST" || !body.empty()) && !r.headers.count("content-type"))
      r.headers["content-type"] = "application/json";
    Response resp = router.handle(r, *services);
    if (!resp.defer) return resp;
    // A deferred response (activation): as the server does, but this caller waits.
    auto done = std::make_shared<std::promise<Response>>();
    auto f = done->get_future();
    resp.defer([done](Response out) { done->set_value(std::move(out)); });
    return f.get();
  }
  nlohmann::json call_json(const std::string& method, const std::string& target, const std::string& body = "",
                           std::map<std::string, std::string> headers = {}) {
    return nlohmann::json::parse(call(method, target, body, std::move(headers)).body);
  }
  /// Polls GET /runs/{id} until it leaves queued/running.
  nlohmann::json wait_run(std::int64_t id, double timeout_s = 60) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    nlohmann::json r;
    while (std::chrono::steady_clock::now() < deadline) {
      r = call_json("GET", "/api/v1/runs/" + std::to_string(id));
      const auto st = r.at("state").get<std::string>();
      if (st != "queued" && st != "running") return r;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return r;
  }

  Store store;
  StreamHub hub;
  std::unique_ptr<EventLog> events;
  std::unique_ptr<LiveRig> rig;
  std::unique_ptr<RunManager> runs;
  std::unique_ptr<ActivationService> activation;
  std::unique_ptr<Services> services;
  Router router;
  std::int64_t safe_id = 0;
};

}  // namespace amb::daemon::test
