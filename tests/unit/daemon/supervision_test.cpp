// Supervision routes without sockets (issue 12 / 13): stop always reaches the
// rig, activation is judged on the running profile (replaceable through the
// API) and never occupies a handler thread, events are stored and paged.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>
#include <vector>

#include "tests/support/marginal_pid.hpp"
#include "tests/unit/daemon/daemon_fixture.hpp"

namespace amb::daemon::test {
namespace {

using nlohmann::json;

json pid_file_scaled(DaemonFixture& d, double kp_scale) {
  json f = d.call_json("GET", "/api/v1/controllers/" + std::to_string(d.safe_id)).at("file");
  for (auto& p : f.at("pid")) p["kp"] = p.at("kp").get<double>() * kp_scale;
  f["name"] = "scaled PID";
  f.erase("checks");
  f.erase("plant_hash");
  return f;
}

std::int64_t upload(DaemonFixture& d, const json& f) {
  auto r = d.call("POST", "/api/v1/controllers", f.dump());
  EXPECT_EQ(r.status, 201) << r.body;
  return json::parse(r.body).at("id").get<std::int64_t>();
}

TEST(Supervision, StopAndEmergencyStopAreAcceptedWhileARunOwnsTheRig) {
  DaemonFixture d;
  auto r = d.call("POST", "/api/v1/runs", R"({"kind":"record","params":{"seconds":30}})");
  ASSERT_EQ(r.status, 202) << r.body;
  const auto run = json::parse(r.body).at("id").get<std::int64_t>();
  EXPECT_EQ(d.call("POST", "/api/v1/rig/commands", R"({"command":"levitate"})").status, 409);
  auto stop = d.call("POST", "/api/v1/rig/commands", R"({"command":"stop"})");
  EXPECT_EQ(stop.status, 200) << stop.body;
  EXPECT_EQ(d.wait_run(run).at("state"), "aborted");
  EXPECT_EQ(d.call("POST", "/api/v1/rig/commands", R"({"command":"emergency_stop"})").status, 200);
  d.events->flush();
  const json ev = d.call_json("GET", "/api/v1/events");
  ASSERT_GE(ev.at("items").size(), 2u);
  EXPECT_EQ(ev.at("items")[0].at("cause"), "emergency_stop");  // newest first
  EXPECT_EQ(ev.at("items")[0].at("severity"), "warning");
  EXPECT_EQ(ev.at("items")[1].at("cause"), "stop");
  EXPECT_EQ(d.call("GET", "/api/v1/events?severity=loud").status, 400);
  EXPECT_TRUE(d.call_json("GET", "/api/v1/events?severity=alarm").at("items").empty());
}

// The issue's must-show: a controller stable on the nominal rig but unstable
// on the running profile's model (a validated model with kx 40 % higher) is
// refused with 409 and the poles; the same controller is accepted on the
// nominal profile.
TEST(Supervision, ActivationJudgesTheRunningProfile) {
  DaemonFixture d;
  const auto put = [&](const json& body) { return d.call("PUT", "/api/v1/rig/profile", body.dump()); };
  EXPECT_EQ(d.call_json("GET", "/api/v1/rig/profile").at("source"), "nominal");
  app::RigProfile stiff = app::paper_rig_profile();
  stiff.kx_scale = 1.4;
  const auto scale = testing::marginal_kp_scale(app::paper_rig_profile(), stiff);
  ASSERT_TRUE(scale);
  const auto id = upload(d, pid_file_scaled(d, *scale));
  const auto path = "/api/v1/controllers/" + std::to_string(id) + "/activate";
  ASSERT_EQ(put({{"profile", {{"preset", "paper-rig"}, {"kx_scale", 1.4}, {"name", "validated, kx +40 %"}}}}).status,
            200);
  auto r = d.call("POST", path);
  ASSERT_EQ(r.status, 409) << r.body;
  const json refusal = json::parse(r.body);
  EXPECT_EQ(refusal.at("reason"), "unstable");
  EXPECT_EQ(refusal.at("checks").at("profile").at("name"), "validated, kx +40 %");
  ASSERT_FALSE(refusal.at("checks").at("poles").empty());
  EXPECT_GE(refusal.at("checks").at("max_pole_modulus").get<double>(), 1.0);
  EXPECT_NE(d.call_json("GET", "/api/v1/rig").at("active_controller").at("id"), id);
  // Back on the nominal profile the same controller is accepted (zone C with
  // the operator's override where the checks ask for one).
  ASSERT_EQ(put({{"reset", true}}).status, 200);
  auto ok = d.call("POST", path);
  if (ok.status == 409 && json::parse(ok.body).value("overridable", false))
    ok = d.call("POST", path, R"({"override":{"reason":"zone C is fine for this test"}})");
  ASSERT_EQ(ok.status, 200) << ok.body;
  EXPECT_EQ(d.call_json("GET", "/api/v1/rig").at("active_controller").at("id"), id);
  EXPECT_EQ(put({{"profile", {{"kx_scale", -1}}}}).status, 422);
  EXPECT_EQ(put({{"validation_run_id", 999}}).status, 404);
  d.events->flush();
  bool refused_logged = false;
  const json items = d.call_json("GET", "/api/v1/events?limit=500").at("items");
  for (const auto& e : items)
    refused_logged = refused_logged || (e.at("kind") == "activation_refused" && e.at("cause") == "unstable");
  EXPECT_TRUE(refused_logged) << items.dump();
}

// This thread's scheduler accounting so far (/proc/thread-self/schedstat, in
// ms): time on a CPU and time runnable but waiting for one (preempted on a
// loaded host). Over a call, wall - on_cpu - runnable is the time the thread
// slept: waiting on a lock, a condition, I/O or a timer -- blocking.
struct ThreadClock {
  double on_cpu_ms = 0, runnable_ms = 0;
  bool known = false;
};
ThreadClock thread_clock() {
  ThreadClock c;
  if (std::FILE* f = std::fopen("/proc/thread-self/schedstat", "r")) {
    unsigned long long run = 0, wait = 0;
    c.known = std::fscanf(f, "%llu %llu", &run, &wait) == 2;
    std::fclose(f);
    c.on_cpu_ms = static_cast<double>(run) * 1e-6;
    c.runnable_ms = static_cast<double>(wait) * 1e-6;
  }
  return c;
}

// 200 concurrent activation and status requests from 4 threads (ambd's
// default handler pool): no handler call blocks for 10 ms -- the activation's
// checks run on the activation service's thread, a full queue answers 429 at
// once, controllers are read from the store's cache. Measured per call from
// the scheduler's accounting: the time it slept (wall - on CPU - runnable) is
// under 10 ms, and so is the time it computed. Time spent runnable but
// preempted is the host's load, not the handler's doing; on a quiet machine
// the wall time itself is well under 10 ms (its p99 is printed). Without
// schedstat the wall time is the bound.
TEST(Supervision, ActivationNeverBlocksAHandlerThread) {
  DaemonFixture d;
  const auto id = upload(d, pid_file_scaled(d, 1.0));
  std::vector<double> ms(200, 0.0), cpu_ms(200, 0.0), slept_ms(200, 0.0);
  std::atomic<bool> schedstat{true};
  std::vector<int> status(200, 0);
  std::atomic<int> next{0};
  std::vector<std::thread> pool;
  for (int t = 0; t < 4; ++t) {
    pool.emplace_back([&] {
      for (int i = next++; i < 200; i = next++) {
        Request r;
        r.method = i % 2 ? "GET" : "POST";
        r.target = i % 2 ? "/api/v1/rig" : "/api/v1/controllers/" + std::to_string(id) + "/activate";
        split_target(r.target, r.path, r.query);
        if (r.method == "POST") r.headers["content-type"] = "application/json";
        const auto c0 = thread_clock();
        const auto t0 = std::chrono::steady_clock::now();
        Response resp = d.router.handle(r, *d.services);
        const auto k = static_cast<std::size_t>(i);
        ms[k] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        const auto c1 = thread_clock();
        cpu_ms[k] = c1.on_cpu_ms - c0.on_cpu_ms;
        slept_ms[k] = ms[k] - cpu_ms[k] - (c1.runnable_ms - c0.runnable_ms);
        if (!c0.known || !c1.known) schedstat = false;
        status[static_cast<std::size_t>(i)] = resp.defer ? 202 : resp.status;
        if (resp.defer) resp.defer([](Response) {});
      }
    });
  }
  for (auto& t : pool) t.join();
  std::vector<double> sorted = ms;
  std::sort(sorted.begin(), sorted.end());
  std::printf("handler time over 200 requests: median %.3f ms, p99 %.3f ms, max %.3f ms; %ld deferred, %ld 429\n",
              sorted[100], sorted[198], sorted[199], std::count(status.begin(), status.end(), 202),
              std::count(status.begin(), status.end(), 429));
  const auto longest = std::max_element(slept_ms.begin(), slept_ms.end());
  std::printf("longest sleep in a handler %.3f ms, request %ld (schedstat %s)\n", *longest,
              static_cast<long>(longest - slept_ms.begin()), schedstat ? "yes" : "no");
  for (std::size_t k = 0; k < ms.size(); ++k) {
    if (!schedstat) {
      EXPECT_LT(ms[k], 10.0) << "request " << k;
      continue;
    }
    EXPECT_LT(slept_ms[k], 10.0) << "request " << k << " slept " << slept_ms[k] << " ms of " << ms[k];
    EXPECT_LT(cpu_ms[k], 10.0) << "request " << k << " computed for " << cpu_ms[k] << " ms";
  }
  for (int i = 1; i < 200; i += 2) EXPECT_EQ(status[static_cast<std::size_t>(i)], 200);
  EXPECT_GT(std::count(status.begin(), status.end(), 202), 0);
}

}  // namespace
}  // namespace amb::daemon::test
