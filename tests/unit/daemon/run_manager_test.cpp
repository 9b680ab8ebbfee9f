// The run manager through the router, on a whole daemon without sockets:
// cross-field checks where a request enters, the bounded queue (429 +
// Retry-After), private simulated rig time that leaves the live rig free,
// heartbeats, resuming an FRF campaign to the uninterrupted result,
// validation on a partial FRF, and a destructor that joins what it started.
#include "daemon/runs/run_manager.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "app/codec/runs.hpp"
#include "app/codec/schema.hpp"
#include "daemon_fixture.hpp"
#include "numerics/campaign/runup.hpp"

namespace amb::daemon {
namespace {

using nlohmann::json;
using test::DaemonFixture;

/// Every POST as a client sends it: JSON, bodyless ones included.
Response post(DaemonFixture& d, const std::string& target, const std::string& body = "") {
  return d.call("POST", target, body, {{"content-type", "application/json"}});
}

std::int64_t started(DaemonFixture& d, const std::string& body) {
  const Response r = post(d, "/api/v1/runs", body);
  EXPECT_EQ(r.status, 202) << r.body;
  return json::parse(r.body).at("id").get<std::int64_t>();
}

std::string run_path(std::int64_t id, const std::string& rest = "") {
  return "/api/v1/runs/" + std::to_string(id) + rest;
}

void wait_state(DaemonFixture& d, std::int64_t id, const std::string& state, double timeout_s = 60) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (d.call_json("GET", run_path(id)).at("state") != state && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_EQ(d.call_json("GET", run_path(id)).at("state"), state) << "run " << id;
}

std::vector<json> rows_of(DaemonFixture& d, std::int64_t id) {
  std::vector<json> rows;
  const json page = d.call_json("GET", run_path(id, "/points?limit=500"));
  for (const auto& it : page.at("items")) rows.push_back(it.at("row"));
  return rows;
}

// A long private FRF campaign: 60 points of the paper's record length, one
// thread, so an abort lands in its middle.
const std::string kLongFrf =
    R"({"kind":"frf","params":{"frequencies":{"start_hz":5,"stop_hz":500,"count":60},"threads":1,"seed":4,)"
    R"("include_nominal_model":false}})";

TEST(RunManager, CrossFieldChecksRefuseAtEntryWithAPointerAndQueueNothing) {
  DaemonFixture d;
  const std::pair<const char*, const char*> cases[] = {
      {R"({"kind":"runup","params":{"max_rpm":800}})", "/params/max_rpm"},
      {R"({"kind":"runup","params":{"table3_at_rpm":[1e9]}})", "/params/table3_at_rpm/0"},
      {R"({"kind":"runup","params":{"max_rpm":3000,"table3_at_rpm":[2000,3500]}})", "/params/table3_at_rpm/1"},
      {R"({"kind":"step-test","params":{"t_on_s":1.0}})", "/params/t_on_s"},
      {R"({"kind":"frf","params":{"discard_samples":20000}})", "/params/discard_samples"},
      {R"({"kind":"frf","params":{"frequencies":{"stop_hz":6000}}})", "/params/frequencies/stop_hz"},
      {R"({"kind":"paper","params":{"runup":{"max_rpm":800}}})", "/params/runup/max_rpm"},
  };
  for (const auto& [body, pointer] : cases) {
    const Response r = post(d, "/api/v1/runs", body);
    EXPECT_EQ(r.status, 422) << body << " -> " << r.body;
    EXPECT_EQ(r.content_type, "application/problem+json") << body;
    EXPECT_EQ(json::parse(r.body).value("pointer", ""), pointer) << body << " -> " << r.body;
  }
  const json detail = json::parse(post(d, "/api/v1/runs", cases[0].first).body);
  EXPECT_NE(detail.at("detail").get<std::string>().find("900"), std::string::npos) << detail.dump();
  EXPECT_TRUE(d.call_json("GET", "/api/v1/runs").at("items").empty());
}

// Issue 13: a run-up request is validated once, where it enters. The schema
// validations of runup_request and the configuration checks (plan_runup, the
// one place a RunupConfig is validated) are counted across the whole run:
// POST, queue, worker, the campaign on the simulated rig, the stored result.
// The CLI's path (the registry's prepare, then run) counts the same.
TEST(RunManager, ARunupRequestIsValidatedOnceFromPostToResult) {
  DaemonFixture d;
  const std::string body =
      R"({"kind":"runup","params":{"max_rpm":1500,"accel_rpm_s":3000,"settle_s":0.05,"dwell_s":0.05,)"
      R"("low_speed_rpm":900}})";
  const auto schema0 = codec::schema_validations("runup_request");
  const auto plans0 = campaign::runup_plans_made();
  const std::int64_t id = started(d, body);
  wait_state(d, id, "completed", 120);
  const json result = d.call_json("GET", run_path(id, "/result"));
  EXPECT_GT(result.at("speeds_rpm").size(), 3u) << "the run-up ran";
  EXPECT_EQ(codec::schema_validations("runup_request") - schema0, 1u);
  EXPECT_EQ(campaign::runup_plans_made() - plans0, 1u);

  const auto schema1 = codec::schema_validations("runup_request");
  const auto plans1 = campaign::runup_plans_made();
  const json cli = codec::find_run_kind("runup")->run(json::parse(body).at("params"), codec::RunContext{});
  EXPECT_EQ(cli.at("speeds_rpm"), result.at("speeds_rpm")) << "the CLI's path computes the same run-up";
  EXPECT_EQ(codec::schema_validations("runup_request") - schema1, 1u);
  EXPECT_EQ(campaign::runup_plans_made() - plans1, 1u);
}

TEST(RunManager, TheQueueIsBoundedAndAFullOneAnswers429WithRetryAfter) {
  RunManagerOptions o;
  o.campaign_threads = 1;
  o.max_queued_runs = 3;
  DaemonFixture d(false, test::temp_db_path("queue"), o);
  const auto blocker = started(d, kLongFrf);  // holds the only worker
  wait_state(d, blocker, "running");
  std::vector<std::int64_t> queued;
  for (int i = 0; i < 3; ++i) queued.push_back(started(d, R"({"kind":"design-pid"})"));
  EXPECT_EQ(d.runs->queued(), 3);
  const Response full = post(d, "/api/v1/runs", R"({"kind":"design-pid"})");
  ASSERT_EQ(full.status, 429) << full.body;
  EXPECT_EQ(full.content_type, "application/problem+json");
  const json p = json::parse(full.body);
  EXPECT_EQ(p.at("status"), 429);
  EXPECT_EQ(p.at("queued"), 3);
  const int retry = std::stoi(full.header("Retry-After"));
  EXPECT_GE(retry, 1);
  EXPECT_LE(retry, 60);
  EXPECT_EQ(d.call_json("GET", "/api/v1/runs?state=queued").at("items").size(), 3u);
  // Aborting a queued run frees its place at once.
  EXPECT_EQ(post(d, run_path(queued[0], "/abort")).status, 202);
  EXPECT_EQ(d.runs->queued(), 2);
  queued.push_back(started(d, R"({"kind":"design-pid"})"));
  EXPECT_EQ(post(d, "/api/v1/runs", R"({"kind":"design-pid"})").status, 429);
  EXPECT_EQ(post(d, run_path(blocker, "/abort")).status, 202);
  for (size_t i = 1; i < queued.size(); ++i) EXPECT_EQ(d.wait_run(queued[i]).at("state"), "completed");
  EXPECT_EQ(d.runs->queued(), 0);
  EXPECT_EQ(post(d, "/api/v1/runs", R"({"kind":"design-pid"})").status, 202);
}

// Issue 13: a simulated run-up took the live rig, so rig commands answered
// 409. A private simulated rig-time run is computation: the live rig stays
// the operator's, and a second one queues instead of being refused.
TEST(RunManager, PrivateSimulatedRigTimeLeavesTheLiveRigFree) {
  DaemonFixture d;
  const auto runup = started(d, R"({"kind":"runup","params":{"accel_rpm_s":20,"max_rpm":10000}})");
  wait_state(d, runup, "running");
  EXPECT_FALSE(d.runs->rig_run());
  const Response lev = post(d, "/api/v1/rig/commands", R"({"command":"levitate"})");
  EXPECT_EQ(lev.status, 200) << lev.body;
  EXPECT_FALSE(d.call_json("GET", "/api/v1/rig").contains("run_id"));
  const auto second = started(d, R"({"kind":"rig","params":{"seconds":0.2}})");
  EXPECT_EQ(d.wait_run(second).at("state"), "completed");
  EXPECT_EQ(d.call_json("GET", run_path(runup)).at("state"), "running");
  EXPECT_EQ(d.call_json("GET", run_path(runup)).at("provenance").at("rig").at("live"), false);
  EXPECT_EQ(post(d, run_path(runup, "/abort")).status, 202);
  // A live run still owns the rig, alone.
  const auto rec = started(d, R"({"kind":"record","params":{"seconds":30}})");
  EXPECT_EQ(d.runs->rig_run(), rec);
  EXPECT_EQ(post(d, "/api/v1/rig/commands", R"({"command":"levitate"})").status, 409);
  EXPECT_EQ(post(d, "/api/v1/runs", R"({"kind":"runup","params":{"live":true}})").status, 409);
  // Issue 12: stop always reaches the rig; it aborts the live run that owns it.
  EXPECT_EQ(post(d, "/api/v1/rig/commands", R"({"command":"stop"})").status, 200);
  EXPECT_EQ(d.wait_run(rec).at("state"), "aborted");
  EXPECT_EQ(post(d, run_path(rec, "/abort")).status, 409);
}

TEST(RunManager, EveryRunningRunHeartbeats) {
  DaemonFixture d;
  const auto id = started(d, kLongFrf);
  wait_state(d, id, "running");
  const json a = d.call_json("GET", run_path(id));
  ASSERT_TRUE(a.at("last_heartbeat_at").is_string()) << a.dump();
  EXPECT_GE(a.at("last_heartbeat_at").get<std::string>(), a.at("started_at").get<std::string>());
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  const json b = d.call_json("GET", run_path(id));
  EXPECT_GT(b.at("last_heartbeat_at").get<std::string>(), a.at("last_heartbeat_at").get<std::string>());
  EXPECT_EQ(post(d, run_path(id, "/abort")).status, 202);
  // An ETA belongs to a running run only.
  EXPECT_TRUE(d.call_json("GET", run_path(id)).at("progress").at("eta_s").is_null());
}

/// Starts kLongFrf and aborts it once it committed at least `points` rows.
std::int64_t aborted_frf(DaemonFixture& d, std::size_t points) {
  const auto id = started(d, kLongFrf);
  while (d.store.point_count(id) < static_cast<std::int64_t>(points) &&
         d.call_json("GET", run_path(id)).at("state") != "completed")
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  EXPECT_EQ(post(d, run_path(id, "/abort")).status, 202);
  d.wait_run(id);
  return id;
}

TEST(RunManager, AnAbortedFrfResumesToTheUninterruptedResult) {
  DaemonFixture d;
  const auto cut = aborted_frf(d, 9);
  const auto kept = rows_of(d, cut);
  ASSERT_GE(kept.size(), 9u);
  ASSERT_LT(kept.size(), 60u) << "the campaign finished before the abort; nothing left to resume";
  const Response r = post(d, run_path(cut, "/resume"));
  ASSERT_EQ(r.status, 202) << r.body;
  const auto resumed = json::parse(r.body).at("id").get<std::int64_t>();
  EXPECT_EQ(r.header("Location"), run_path(resumed));
  const json run = d.wait_run(resumed, 120);
  ASSERT_EQ(run.at("state"), "completed") << run.dump();
  EXPECT_EQ(run.at("resumed_from_run_id"), cut);
  EXPECT_EQ(run.at("provenance").at("resumed_from").at("points_kept"), kept.size());
  EXPECT_EQ(d.call_json("GET", run_path(cut)).at("resumed_by_run_id"), resumed);
  EXPECT_EQ(d.call_json("GET", run_path(cut)).at("state"), "aborted");  // its record stays as it was
  // The same campaign without interruption: the same rows, the same FRF.
  const auto whole = started(d, kLongFrf);
  ASSERT_EQ(d.wait_run(whole, 120).at("state"), "completed");
  const auto rows = rows_of(d, resumed);
  EXPECT_EQ(rows, rows_of(d, whole));
  for (size_t k = 0; k < kept.size(); ++k) EXPECT_EQ(rows[k], kept[k]) << "kept row " << k;
  const json a = d.call_json("GET", run_path(resumed, "/result")), b = d.call_json("GET", run_path(whole, "/result"));
  for (const char* key : {"frequencies_hz", "G_re", "G_im", "coherence", "std_error", "max_abs_y_um", "ticks"})
    EXPECT_EQ(a.at(key), b.at(key)) << key;
  EXPECT_EQ(a.at("resumed").at("points_kept"), kept.size());
  // Once resumed, it is the resumed run that carries the campaign on.
  EXPECT_EQ(post(d, run_path(cut, "/resume")).status, 409);
  EXPECT_EQ(post(d, run_path(whole, "/resume")).status, 409);  // completed: nothing to resume
  const auto pid = started(d, R"({"kind":"design-pid"})");
  d.wait_run(pid);
  EXPECT_EQ(post(d, run_path(pid, "/resume")).status, 409);  // not an frf run
  EXPECT_EQ(post(d, run_path(9999, "/resume")).status, 404);
}

TEST(RunManager, ResumeRefusesACampaignWhoseParametersChanged) {
  const std::string db = test::temp_db_path("resume_changed");
  std::int64_t cut = 0;
  {
    DaemonFixture d(false, db);
    cut = aborted_frf(d, 2);
  }
  RunManagerOptions o;
  o.sim_rig = {{"kx_scale", 1.3}};  // another simulated rig than the one the points were measured on
  DaemonFixture d(false, db, o);
  const Response r = post(d, run_path(cut, "/resume"));
  EXPECT_EQ(r.status, 409) << r.body;
  EXPECT_EQ(json::parse(r.body).at("title"), "Campaign changed");
}

TEST(RunManager, ValidationUsesAnUnfinishedFrfsCommittedPointsAndSaysSo) {
  DaemonFixture d;
  const auto cut = aborted_frf(d, 10);
  const auto n = d.store.point_count(cut);
  ASSERT_LT(n, 60);
  const auto v = started(d, R"({"kind":"validation","frf_run_id":)" + std::to_string(cut) + "}");
  const json run = d.wait_run(v, 120);
  ASSERT_EQ(run.at("state"), "completed") << run.dump();
  EXPECT_EQ(run.at("provenance").at("frf_run").at("points"), n);
  const json res = d.call_json("GET", run_path(v, "/result"));
  EXPECT_EQ(res.at("measured_frf").at("partial"), true);
  EXPECT_EQ(res.at("measured_frf").at("points"), n);
  EXPECT_EQ(res.at("measured_frf").at("frf_run_id"), cut);
  EXPECT_EQ(res.at("measured_frf").at("state"), "aborted");
  EXPECT_EQ(res.at("frequencies_hz").size(), static_cast<std::size_t>(n));
  // Too few points: refused where the request enters, pointing at the run.
  const auto few = aborted_frf(d, 1);
  if (d.store.point_count(few) < 8) {
    const Response r = post(d, "/api/v1/runs", R"({"kind":"validation","frf_run_id":)" + std::to_string(few) + "}");
    EXPECT_EQ(r.status, 409) << r.body;
    EXPECT_EQ(json::parse(r.body).at("pointer"), "/frf_run_id");
    EXPECT_EQ(json::parse(r.body).at("min_points"), 8);
  }
}

std::size_t thread_count() {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator("/proc/self/task")) ++n;
  return n;
}

// ~RunManager used to detach its threads, which capture `this`. Now it
// joins them: with runs in flight on the pool (an abortable campaign and a
// design that does not poll its abort flag) and on the rig thread, no thread
// the manager started outlives it.
TEST(RunManager, TheDestructorJoinsEveryThreadItStarted) {
  DaemonFixture d;  // its own run manager stays idle
  const std::size_t before = thread_count();
  auto runs = std::make_unique<RunManager>(d.store, d.hub, d.rig.get(), RunManagerOptions{});
  const auto frf = runs->start(json::parse(kLongFrf)).at("id").get<std::int64_t>();
  const auto lqg = runs->start({{"kind", "design-lqg"}, {"params", {{"lqg", {{"preset", "LQG2"}}}}}}).at("id");
  const auto rec = runs->start({{"kind", "record"}, {"params", {{"seconds", 30}}}}).at("id");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (d.store.run(frf)->at("state") != "running" && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_GT(thread_count(), before);
  runs.reset();
  EXPECT_EQ(thread_count(), before);
  EXPECT_EQ(d.store.run(frf)->at("state"), "aborted");
  EXPECT_EQ(d.store.run(rec.get<std::int64_t>())->at("state"), "aborted");
  const json design = d.store.run(lqg.get<std::int64_t>())->at("state");  // done already, or aborted unfinished
  EXPECT_TRUE(design == "aborted" || design == "completed") << design;
}

}  // namespace
}  // namespace amb::daemon
