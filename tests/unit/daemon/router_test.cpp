// Handler tests without sockets: the router answers hand-built Requests on a
// whole daemon (temporary database, live simulated rig, run manager).
#include "daemon/api/router.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <set>

#include "daemon_fixture.hpp"

namespace amb::daemon {
namespace {

using nlohmann::json;
using test::DaemonFixture;

TEST(Router, HealthAndUnknownRoutesAndMethods) {
  DaemonFixture d;
  auto h = d.call("GET", "/api/v1/health");
  EXPECT_EQ(h.status, 200);
  const json j = json::parse(h.body);
  EXPECT_EQ(j.at("status"), "ok");
  EXPECT_EQ(j.at("database"), "ok");
  EXPECT_EQ(j.at("rig").at("lifecycle"), "configured");
  auto nf = d.call("GET", "/api/v1/nothing");
  EXPECT_EQ(nf.status, 404);
  EXPECT_EQ(nf.content_type, "application/problem+json");
  auto m = d.call("DELETE", "/api/v1/runs");
  EXPECT_EQ(m.status, 405);
  EXPECT_EQ(m.header("Allow"), "GET, POST");
  EXPECT_EQ(d.call("GET", "/api/v1/runs/abc").status, 404);
  EXPECT_EQ(d.call("GET", "/api/v1/runs/999").status, 404);
}

TEST(Router, BodyProblemsAre400_413_415_422WithPointers) {
  DaemonFixture d;
  EXPECT_EQ(d.call("POST", "/api/v1/rig/commands", "{").status, 400);
  EXPECT_EQ(d.call("POST", "/api/v1/rig/commands", "").status, 400);
  // found by the fuzzer: a number out of double range is a bad body, not a 500
  EXPECT_EQ(d.call("POST", "/api/v1/rig/commands", R"({"command":"speed","speed_rpm":1e999})").status, 400);
  // found by the fuzzer: an error message quoting bytes that are not UTF-8 still serialises
  auto latin1 = d.call("POST", "/api/v1/rig/commands", "{\"command\xfe\xff");
  EXPECT_EQ(latin1.status, 400);
  EXPECT_TRUE(json::accept(latin1.body)) << latin1.body;
  EXPECT_EQ(d.call("POST", "/api/v1/rig/commands", R"({"command":"levitate"})", {{"content-type", "text/plain"}}).status,
            415);
  auto unknown = d.call("POST", "/api/v1/rig/commands", R"({"command":"levitate","colour":"red"})");
  EXPECT_EQ(unknown.status, 422);
  EXPECT_EQ(json::parse(unknown.body).at("pointer"), "/colour");
  auto fast = d.call("POST", "/api/v1/rig/commands", R"({"command":"speed","speed_rpm":12000})");
  EXPECT_EQ(fast.status, 422);
  EXPECT_EQ(json::parse(fast.body).at("pointer"), "/speed_rpm");
  auto nospeed = d.call("POST", "/api/v1/rig/commands", R"({"command":"speed"})");
  EXPECT_EQ(nospeed.status, 422);
  const std::string big(d.services->options.body_limit + 1, ' ');
  EXPECT_EQ(d.call("POST", "/api/v1/models", big).status, 413);
  auto bad_run = d.call("POST", "/api/v1/runs", R"({"kind":"rig","params":{"seconds":-1}})");
  EXPECT_EQ(bad_run.status, 422);
  EXPECT_EQ(json::parse(bad_run.body).at("pointer"), "/params/seconds");
  auto kind = d.call("POST", "/api/v1/runs", R"({"kind":"nonsense"})");
  EXPECT_EQ(kind.status, 422);
  EXPECT_EQ(json::parse(kind.body).at("pointer"), "/kind");
  auto rpm = d.call("POST", "/api/v1/runs", R"({"kind":"rig","params":{"speed_rpm":10001}})");
  EXPECT_EQ(rpm.status, 422);
  EXPECT_EQ(d.call("GET", "/api/v1/runs?limit=0").status, 400);
  EXPECT_EQ(d.call("GET", "/api/v1/runs?cursor=x").status, 400);
}

TEST(Router, RigCommandsDriveTheLiveLoop) {
  DaemonFixture d;
  // The loop thread runs SCHED_OTHER here and may be starved for a while on a
  // loaded machine: poll for what each command leads to.
  auto rig_until = [&](const std::function<bool(const json&)>& ok) {
    json r;
    for (int i = 0; i < 300; ++i) {
      r = d.call_json("GET", "/api/v1/rig");
      if (ok(r)) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return r;
  };
  auto r = d.call_json("POST", "/api/v1/rig/commands", R"({"command":"levitate"})");
  EXPECT_TRUE(r.at("levitate_command").get<bool>());
  r = rig_until([](const json& s) { return s.at("lifecycle") == "levitated"; });
  EXPECT_EQ(r.at("lifecycle"), "levitated") << r.dump();
  r = d.call_json("POST", "/api/v1/rig/commands", R"({"command":"speed","speed_rpm":600})");
  EXPECT_DOUBLE_EQ(r.at("speed_command_rpm").get<double>(), 600.0);
  r = rig_until([](const json& s) {
    return s.at("speed_rpm").get<double>() > 1.0 && s.at("rt").at("ticks").get<double>() > 100;
  });
  EXPECT_GT(r.at("speed_rpm").get<double>(), 1.0);  // spinning up at 200 rad/s^2
  EXPECT_GT(r.at("rt").at("ticks").get<double>(), 100);
  EXPECT_EQ(r.at("backend"), "sim");
  EXPECT_EQ(r.at("active_controller").at("id"), d.safe_id);
  r = d.call_json("POST", "/api/v1/rig/commands", R"({"command":"stop"})");
  EXPECT_DOUBLE_EQ(r.at("speed_command_rpm").get<double>(), 0.0);
  r = rig_until([](const json& s) { return s.at("lifecycle") == "configured"; });
  EXPECT_EQ(r.at("lifecycle"), "configured") << r.dump();
}

TEST(Router, AuthRolesGive401And403) {
  DaemonFixture d(true);
  d.store.insert_token(hash_hex("view-token"), "viewer");
  d.store.insert_token(hash_hex("op-token"), "operator");
  EXPECT_EQ(d.call("GET", "/api/v1/health").status, 200);  // no auth needed
  EXPECT_EQ(d.call("GET", "/api/v1/rig").status, 401);
  EXPECT_EQ(d.call("GET", "/api/v1/rig", "", {{"authorization", "Bearer wrong"}}).status, 401);
  EXPECT_EQ(d.call("GET", "/api/v1/rig", "", {{"authorization", "Bearer view-token"}}).status, 200);
  EXPECT_EQ(d.call_json("GET", "/api/v1/whoami", "", {{"authorization", "Bearer view-token"}}).at("role"), "viewer");
  const std::string cmd = R"({"command":"clear_fault"})";
  auto f = d.call("POST", "/api/v1/rig/commands", cmd, {{"authorization", "Bearer view-token"}});
  EXPECT_EQ(f.status, 403);
  EXPECT_EQ(f.content_type, "application/problem+json");
  EXPECT_EQ(d.call("POST", "/api/v1/rig/commands", cmd, {{"authorization", "Bearer op-token"}}).status, 200);
  // Issue 12: tokens only in the Authorization header, except on the WebSocket
  // upgrade (was 200: a token in a URL ends up in logs and histories).
  EXPECT_EQ(d.call("GET", "/api/v1/rig?access_token=view-token").status, 401);
}

TEST(Router, IdempotencyKeyReplaysTheFirstResponseAndRefusesAnotherBody) {
  DaemonFixture d;
  const std::string body = R"({"name":"rig A","preset":"paper-rig"})";
  auto a = d.call("POST", "/api/v1/models", body, {{"idempotency-key", "k1"}});
  ASSERT_EQ(a.status, 201);
  auto b = d.call("POST", "/api/v1/models", body, {{"idempotency-key", "k1"}});
  EXPECT_EQ(b.status, 201);
  EXPECT_EQ(b.body, a.body);
  EXPECT_EQ(b.header("Location"), a.header("Location"));
  EXPECT_EQ(d.call_json("GET", "/api/v1/models").at("items").size(), 1u);  // created once
  auto c = d.call("POST", "/api/v1/models", R"({"name":"rig B","preset":"paper-rig"})", {{"idempotency-key", "k1"}});
  EXPECT_EQ(c.status, 422);
}

TEST(Router, ModelsCreateListGetModesAndCampbell) {
  DaemonFixture d;
  auto m = d.call("POST", "/api/v1/models", R"({"name":"paper","preset":"paper-rig"})");
  ASSERT_EQ(m.status, 201) << m.body;
  const json model = json::parse(m.body);
  const std::string loc = m.header("Location");
  EXPECT_EQ(loc, "/api/v1/models/" + std::to_string(model.at("id").get<int>()));
  EXPECT_TRUE(model.at("rotor").is_object());
  EXPECT_EQ(model.at("hash").get<std::string>().size(), 64u);
  auto modes = d.call("GET", loc + "/modes?speed_rpm=0&count=4");
  EXPECT_EQ(modes.status, 200) << modes.body;
  auto camp = d.call("GET", loc + "/campbell?max_rpm=10000&points=11");
  EXPECT_EQ(camp.status, 200) << camp.body;
  EXPECT_TRUE(json::parse(camp.body).contains("campbell"));
  EXPECT_EQ(d.call("POST", "/api/v1/models", R"({"name":"x","preset":"paper-rig","rotor":{}})").status, 422);
  auto bad_rotor = d.call("POST", "/api/v1/models", R"({"name":"x","rotor":{"shaft":3}})");
  EXPECT_EQ(bad_rotor.status, 422);
  EXPECT_EQ(json::parse(bad_rotor.body).at("pointer").get<std::string>().rfind("/rotor", 0), 0u);
}

TEST(Router, DesignRunsStoreControllersAndActivationChecksStability) {
  DaemonFixture d;
  // An LQG design run: its result is a controller file, stored as a controller.
  auto r = d.call("POST", "/api/v1/runs", R"({"kind":"design-lqg","params":{"lqg":{"preset":"LQG2"}}})");
  ASSERT_EQ(r.status, 202) << r.body;
  const auto id = json::parse(r.body).at("id").get<std::int64_t>();
  EXPECT_EQ(r.header("Location"), "/api/v1/runs/" + std::to_string(id));
  const json run = d.wait_run(id);
  ASSERT_EQ(run.at("state"), "completed") << run.dump();
  const auto cid = run.at("result_controller_id").get<std::int64_t>();
  EXPECT_EQ(run.at("controller_id"), cid);
  EXPECT_EQ(run.at("provenance").at("software").at("name"), "ambd");
  EXPECT_EQ(run.at("provenance").at("params_hash").get<std::string>().size(), 64u);
  EXPECT_EQ(run.at("progress").at("fraction"), 1.0);
  const json c = d.call_json("GET", "/api/v1/controllers/" + std::to_string(cid));
  EXPECT_EQ(c.at("run_id"), id);
  EXPECT_EQ(c.at("file").at("format"), "amb-controller/1");
  // Issue 12: zone C (LQG2's 420 Hz peak) needs an operator override with a reason.
  auto act = d.call("POST", "/api/v1/controllers/" + std::to_string(cid) + "/activate");
  if (act.status == 409) {
    const json np = json::parse(act.body);
    ASSERT_EQ(np.at("reason"), "iso14839_zone_C") << act.body;
    EXPECT_EQ(np.at("overridable"), true);
    act = d.call("POST", "/api/v1/controllers/" + std::to_string(cid) + "/activate",
                 R"({"override":{"reason":"unit test: zone C accepted"}})");
  }
  ASSERT_EQ(act.status, 200) << act.body;
  EXPECT_EQ(json::parse(act.body).at("active_controller").at("id"), cid);

  // An unstable PID is refused with its poles.
  r = d.call("POST", "/api/v1/runs", R"({"kind":"design-pid","params":{"pid":[{"kp":-20000,"ki":0,"kd":16}]}})");
  ASSERT_EQ(r.status, 202) << r.body;
  const json bad = d.wait_run(json::parse(r.body).at("id").get<std::int64_t>());
  ASSERT_EQ(bad.at("state"), "completed") << bad.dump();
  const auto bad_id = bad.at("result_controller_id").get<std::int64_t>();
  auto refused = d.call("POST", "/api/v1/controllers/" + std::to_string(bad_id) + "/activate");
  ASSERT_EQ(refused.status, 409) << refused.body;
  const json p = json::parse(refused.body);
  EXPECT_EQ(p.at("reason"), "unstable");
  EXPECT_GT(p.at("checks").at("max_pole_modulus").get<double>(), 1.0);
  ASSERT_FALSE(p.at("checks").at("poles").empty());
  EXPECT_EQ(p.at("checks").at("poles")[0].size(), 2u);
  EXPECT_EQ(d.call_json("GET", "/api/v1/rig").at("active_controller").at("id"), cid);  // unchanged

  // Result as JSON and CSV.
  EXPECT_EQ(d.call("GET", "/api/v1/runs/" + std::to_string(id) + "/result").status, 200);
  auto csv = d.call("GET", "/api/v1/runs/" + std::to_string(id) + "/result?format=csv");
  EXPECT_EQ(csv.status, 200);
  EXPECT_EQ(csv.content_type, "text/csv");
  EXPECT_FALSE(csv.body.empty());
}

TEST(Router, UploadedControllerAndListsPage) {
  DaemonFixture d;
  json file = codec::run_design_command("design-pid", json{{"preset", "paper-rig"}});
  file["name"] = "uploaded PID";
  auto up = d.call("POST", "/api/v1/controllers", file.dump());
  ASSERT_EQ(up.status, 201) << up.body;
  auto bad = d.call("POST", "/api/v1/controllers", R"({"format":"amb-controller/1","kind":"pid","ts_s":1e-4,"x":1})");
  EXPECT_EQ(bad.status, 422);
  auto page = d.call_json("GET", "/api/v1/controllers?limit=1");
  EXPECT_EQ(page.at("items").size(), 1u);
  ASSERT_TRUE(page.at("next_cursor").is_string());
  auto page2 = d.call_json("GET", "/api/v1/controllers?limit=1&cursor=" + page.at("next_cursor").get<std::string>());
  EXPECT_EQ(page2.at("items").size(), 1u);
  EXPECT_TRUE(page2.at("next_cursor").is_null());
}

// Runs on the live rig are one at a time; since issue 13 a private
// simulated rig-time run (kind rig) is not one of them: it is accepted while
// a record owns the live rig (it used to be refused with 409 here), and a
// second live run is what is refused.
TEST(Router, LiveRigRunsAreOneAtATimeRecordKeepsSamplesAndAbortWorks) {
  DaemonFixture d;
  auto a = d.call("POST", "/api/v1/runs", R"({"kind":"record","params":{"seconds":30,"rate_hz":200,"chunk_s":0.05}})");
  ASSERT_EQ(a.status, 202) << a.body;
  const auto id = json::parse(a.body).at("id").get<std::int64_t>();
  auto b = d.call("POST", "/api/v1/runs", R"({"kind":"frf","params":{"live":true,"frequencies_hz":[20]}})");
  EXPECT_EQ(b.status, 409);
  EXPECT_EQ(d.call("POST", "/api/v1/rig/commands", R"({"command":"levitate"})").status, 409);
  EXPECT_EQ(d.call_json("GET", "/api/v1/rig").at("run_id"), id);
  // Until six chunks and more than 40 samples are committed. Chunks are 50 ms
  // of wall time; on a loaded machine the simulated rig runs slower than wall
  // time, so six chunks held only 36 samples: wait for the samples themselves.
  for (int i = 0; i < 500; ++i) {
    const auto pts = d.call_json("GET", "/api/v1/runs/" + std::to_string(id) + "/points?limit=500");
    const auto now = d.call("GET", "/api/v1/runs/" + std::to_string(id) + "/samples?format=binary");
    const std::string committed = now.status == 200 ? now.header("X-Amb-Samples") : "";
    if (pts.at("items").size() >= 6 && !committed.empty() && std::stoul(committed) > 40) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  // Started after the record's first samples, so that its simulation does not compete with the samples counted below.
  auto private_rig = d.call("POST", "/api/v1/runs", R"({"kind":"rig","params":{"seconds":0.1}})");
  EXPECT_EQ(private_rig.status, 202) << private_rig.body;
  auto ab = d.call("POST", "/api/v1/runs/" + std::to_string(id) + "/abort");
  EXPECT_EQ(ab.status, 202);
  EXPECT_EQ(json::parse(ab.body).at("state"), "aborted");
  EXPECT_EQ(d.call("POST", "/api/v1/runs/" + std::to_string(id) + "/abort").status, 409);
  const json run = d.wait_run(id);
  EXPECT_EQ(run.at("state"), "aborted");
  auto pts = d.call_json("GET", "/api/v1/runs/" + std::to_string(id) + "/points?limit=500");
  EXPECT_GE(pts.at("items").size(), 3u);
  auto csv = d.call("GET", "/api/v1/runs/" + std::to_string(id) + "/samples?format=csv");
  ASSERT_EQ(csv.status, 200) << csv.body;
  EXPECT_EQ(csv.body.rfind("t_s,speed_rpm,amb1_x_um", 0), 0u);
  auto bin = d.call("GET", "/api/v1/runs/" + std::to_string(id) + "/samples?format=binary");
  ASSERT_EQ(bin.status, 200);
  const auto n = std::stoul(bin.header("X-Amb-Samples"));
  EXPECT_GT(n, 40u);  // ~200 Hz for ~0.4 s
  EXPECT_EQ(bin.body.size(), n * 12 * sizeof(float));
  // The rig is free again once the record function returned.
  for (int i = 0; i < 100 && d.runs->rig_run(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  auto rig = d.call("POST", "/api/v1/runs", R"({"kind":"rig","params":{"seconds":0.2}})");
  ASSERT_EQ(rig.status, 202) << rig.body;
  const json done = d.wait_run(json::parse(rig.body).at("id").get<std::int64_t>());
  EXPECT_EQ(done.at("state"), "completed");
  EXPECT_GT(d.store.event_count(done.at("id").get<std::int64_t>()), 0);
  EXPECT_EQ(d.call("GET", "/api/v1/runs/" + std::to_string(done.at("id").get<int>()) + "/samples").status, 404);
  auto list = d.call_json("GET", "/api/v1/runs?state=aborted");
  EXPECT_EQ(list.at("items").size(), 1u);
}

TEST(Router, ShutdownRecordsActiveRunsAsAborted) {
  auto d = std::make_unique<DaemonFixture>();
  auto a = d->call("POST", "/api/v1/runs", R"({"kind":"record","params":{"seconds":30}})");
  ASSERT_EQ(a.status, 202);
  const auto id = json::parse(a.body).at("id").get<std::int64_t>();
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_TRUE(d->runs->shutdown(std::chrono::seconds(5)));
  EXPECT_EQ(d->store.run(id)->at("state"), "aborted");
  EXPECT_EQ(d->call("POST", "/api/v1/runs", R"({"kind":"check"})").status, 503);
}

// The checked-in OpenAPI document and the router agree: every route is
// documented, and every documented path answers (neither 404 nor 405).
TEST(Router, OpenApiDocumentAndRouteTableAgree) {
  DaemonFixture d;
  const json doc = d.call_json("GET", "/api/v1/openapi.json");
  ASSERT_TRUE(doc.contains("paths"));
  EXPECT_EQ(doc.at("openapi").get<std::string>().rfind("3.", 0), 0u);
  std::set<std::pair<std::string, std::string>> documented;
  for (const auto& [path, ops] : doc.at("paths").items())
    for (const auto& [method, op] : ops.items()) {
      std::string m = method;
      for (auto& ch : m) ch = static_cast<char>(std::toupper(ch));
      documented.insert({m, path});
    }
  for (const auto& r : d.router.routes())
    EXPECT_TRUE(documented.count({r.method, r.pattern})) << r.method << " " << r.pattern << " is not in openapi.json";
  // Ids that exist, so that {id} routes reach their handler.
  auto model = d.call_json("POST", "/api/v1/models", R"({"name":"m","preset":"paper-rig"})");
  // A record run: it has a result, points and samples, so every runs/{id} route has something to answer.
  auto run = d.call_json("POST", "/api/v1/runs", R"({"kind":"record","params":{"seconds":0.3,"rate_hz":100}})");
  EXPECT_EQ(d.wait_run(run.at("id").get<std::int64_t>()).at("state"), "completed");
  const auto token = d.store.insert_token(hash_hex("a token to list and revoke"), "viewer");
  // An activation (of the safe PID) so that activations/{id} has one to answer.
  const auto activation = d.call_json("POST", "/api/v1/controllers/" + std::to_string(d.safe_id) + "/activate", "{}");
  for (const auto& [method, path] : documented) {
    std::string p = path;
    const auto pos = p.find("{id}");
    if (pos != std::string::npos) {
      std::string id = std::to_string(d.safe_id);
      if (p.rfind("/api/v1/models", 0) == 0) id = std::to_string(model.at("id").get<int>());
      if (p.rfind("/api/v1/runs", 0) == 0) id = std::to_string(run.at("id").get<int>());
      if (p.rfind("/api/v1/tokens", 0) == 0) id = std::to_string(token);
      if (p.rfind("/api/v1/activations", 0) == 0) id = std::to_string(activation.at("activation_id").get<int>());
      p.replace(pos, 4, id);
    }
    const auto resp = d.call(method, p, method == "POST" ? "{}" : "");
    EXPECT_NE(resp.status, 404) << method << " " << p << ": " << resp.body;
    EXPECT_NE(resp.status, 405) << method << " " << p;
  }
}

}  // namespace
}  // namespace amb::daemon

namespace amb::daemon {
namespace {

TEST(Router, NonRigRunsRunConcurrentlyOnTheWorkers) {
  test::DaemonFixture d;
  std::vector<std::int64_t> ids;
  for (int i = 0; i < 6; ++i) {
    auto r = d.call("POST", "/api/v1/runs", R"({"kind":"design-pid"})");
    ASSERT_EQ(r.status, 202) << r.body;
    ids.push_back(nlohmann::json::parse(r.body).at("id").get<std::int64_t>());
  }
  for (auto id : ids) EXPECT_EQ(d.wait_run(id, 30).at("state"), "completed") << id;
  auto failed = d.call_json("POST", "/api/v1/runs", R"({"kind":"check"})");  // no controller: the function refuses
  const auto f = d.wait_run(failed.at("id").get<std::int64_t>());
  EXPECT_EQ(f.at("state"), "failed");
  EXPECT_EQ(f.at("error").at("pointer"), "/controller");
}

}  // namespace
}  // namespace amb::daemon
