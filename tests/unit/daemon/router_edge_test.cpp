// The router's edge duties on a whole daemon without sockets: JSON on every
// POST (415), tokens only in the header, the failed-token throttle and its
// audit, token listing and revocation, compute limits, and the lane of each
// route.
#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "daemon/api/router.hpp"
#include "daemon_fixture.hpp"

namespace amb::daemon {
namespace {

using nlohmann::json;
using test::DaemonFixture;

Response call_from(DaemonFixture& d, const std::string& method, const std::string& target,
                   std::map<std::string, std::string> headers, const std::string& remote = "127.0.0.1",
                   const std::string& body = "") {
  Request r;
  r.method = method;
  r.target = target;
  split_target(target, r.path, r.query);
  r.headers = std::move(headers);
  r.body = body;
  r.remote_address = remote;
  return d.router.handle(r, *d.services);
}

std::map<std::string, std::string> bearer(const std::string& t) { return {{"authorization", "Bearer " + t}}; }

TEST(RouterEdge, JsonMediaTypes) {
  for (const char* ok : {"application/json", "application/json; charset=utf-8", "APPLICATION/JSON",
                         " application/json ", "application/merge-patch+json"})
    EXPECT_TRUE(is_json_media_type(ok)) << ok;
  for (const char* bad : {"", "text/plain", "text/plain; x=application/json", "application/jsonx", "application/+json",
                          "multipart/form-data", "application/x-www-form-urlencoded", "text/json+json"})
    EXPECT_FALSE(is_json_media_type(bad)) << bad;
}

TEST(RouterEdge, EveryPostNeedsJsonContentTypeEvenWithoutABody) {
  DaemonFixture d;
  // What fetch(..., {mode: 'no-cors'}) can send: text/plain, or nothing.
  auto lev = call_from(d, "POST", "/api/v1/rig/commands", {{"content-type", "text/plain"}}, "127.0.0.1",
                       R"({"command":"levitate"})");
  EXPECT_EQ(lev.status, 415);
  EXPECT_EQ(lev.content_type, "application/problem+json");
  auto speed = call_from(d, "POST", "/api/v1/rig/commands", {}, "127.0.0.1", R"({"command":"speed","speed_rpm":9500})");
  EXPECT_EQ(speed.status, 415);
  auto act = call_from(d, "POST", "/api/v1/controllers/" + std::to_string(d.safe_id) + "/activate", {});
  EXPECT_EQ(act.status, 415) << act.body;
  EXPECT_NE(json::parse(act.body).at("detail").get<std::string>().find("also one without a body"), std::string::npos);
  EXPECT_EQ(call_from(d, "POST", "/api/v1/runs/1/abort", {{"content-type", "application/x-www-form-urlencoded"}}).status,
            415);
  const json rig = d.call_json("GET", "/api/v1/rig");
  EXPECT_FALSE(rig.at("levitate_command").get<bool>());
  EXPECT_DOUBLE_EQ(rig.at("speed_command_rpm").get<double>(), 0.0);
  EXPECT_EQ(rig.at("swaps").get<int>(), 0) << rig.dump();
  // The same requests as JSON go through.
  EXPECT_EQ(call_from(d, "POST", "/api/v1/rig/commands", {{"content-type", "application/json; charset=utf-8"}},
                      "127.0.0.1", R"({"command":"clear_fault"})")
                .status,
            200);
  EXPECT_EQ(call_from(d, "POST", "/api/v1/runs/999/abort", {{"content-type", "application/json"}}).status, 404);
}

TEST(RouterEdge, TokensOnlyInTheHeaderExceptOnTheWebSocketUpgrade) {
  DaemonFixture d(true);
  d.store.insert_token(hash_hex("view-token"), "viewer");
  auto q = call_from(d, "GET", "/api/v1/rig?access_token=view-token", {});
  EXPECT_EQ(q.status, 401);
  EXPECT_NE(json::parse(q.body).at("detail").get<std::string>().find("WebSocket upgrade only"), std::string::npos);
  Request up;
  up.method = "GET";
  up.target = "/api/v1/stream?access_token=view-token";
  split_target(up.target, up.path, up.query);
  Response err;
  EXPECT_EQ(Router::authenticate(up, *d.services, err, true), Role::kViewer);
  EXPECT_FALSE(Router::authenticate(up, *d.services, err));
  EXPECT_EQ(err.status, 401);
}

TEST(RouterEdge, FailedTokensAreThrottledPerAddressAndAudited) {
  DaemonFixture d(true);
  d.store.insert_token(hash_hex("op-token"), "operator");
  const int n = d.services->token_guard->options().max_failures;
  for (int i = 0; i < n; ++i)
    ASSERT_EQ(call_from(d, "GET", "/api/v1/rig", bearer("guess-" + std::to_string(i)), "10.1.2.3").status, 401) << i;
  auto t0 = std::chrono::steady_clock::now();
  auto limited = call_from(d, "GET", "/api/v1/rig", bearer("guess-x"), "10.1.2.3");
  const double refuse_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("throttled answer in %.3f ms (refused, not slept)\n", refuse_ms);
  ASSERT_EQ(limited.status, 429) << limited.body;
  EXPECT_EQ(limited.content_type, "application/problem+json");
  const int retry = std::stoi(limited.header("Retry-After"));
  EXPECT_GE(retry, 1);
  EXPECT_LE(retry, 60);
  // The right token from the throttled address is refused too (else the 200 would tell the guess)...
  EXPECT_EQ(call_from(d, "GET", "/api/v1/rig", bearer("op-token"), "10.1.2.3").status, 429);
  // ...another address is not affected, and requests without a token are not throttled.
  EXPECT_EQ(call_from(d, "GET", "/api/v1/rig", bearer("op-token"), "127.0.0.1").status, 200);
  EXPECT_EQ(call_from(d, "GET", "/api/v1/health", {}, "10.1.2.3").status, 200);

  auto audit = json::parse(call_from(d, "GET", "/api/v1/tokens/audit?limit=500", bearer("op-token")).body);
  int unknown = 0, throttled = 0;
  for (const auto& a : audit.at("items")) {
    if (a.at("outcome") == "unknown_token") {
      ++unknown;
      EXPECT_EQ(a.at("remote"), "10.1.2.3");
      EXPECT_EQ(a.at("path"), "/api/v1/rig");
      EXPECT_EQ(a.at("fingerprint").get<std::string>().size(), 12u);
    }
    if (a.at("outcome") == "throttled") ++throttled;
  }
  EXPECT_EQ(unknown, n);  // refused while throttled: not written again
  EXPECT_EQ(throttled, 1);
  EXPECT_EQ(audit.dump().find("guess-"), std::string::npos) << "a presented token was stored";
}

TEST(RouterEdge, TokensAreListedWithoutSecretsAndCanBeRevoked) {
  DaemonFixture d(true);
  const auto op = d.store.insert_token(hash_hex("op-token"), "operator");
  const auto view = d.store.insert_token(hash_hex("view-token"), "viewer");
  const auto unused = d.store.insert_token(hash_hex("unused-token"), "viewer");
  EXPECT_EQ(call_from(d, "GET", "/api/v1/tokens", bearer("view-token")).status, 403);
  auto list = call_from(d, "GET", "/api/v1/tokens", bearer("op-token"));
  ASSERT_EQ(list.status, 200) << list.body;
  const json items = json::parse(list.body).at("items");
  ASSERT_EQ(items.size(), 3u);
  EXPECT_EQ(list.body.find(hash_hex("op-token")), std::string::npos);
  EXPECT_EQ(list.body.find("op-token"), std::string::npos);
  for (const auto& t : items) {
    EXPECT_FALSE(t.contains("hash"));
    for (const char* k : {"id", "role", "created_at", "last_used_at", "revoked_at", "revoked"}) EXPECT_TRUE(t.contains(k)) << k;
  }
  // Newest first; a token that authenticated (even for a 403) has been used.
  ASSERT_EQ(items[0].at("id"), unused);
  ASSERT_EQ(items[1].at("id"), view);
  ASSERT_EQ(items[2].at("id"), op);
  EXPECT_TRUE(items[0].at("last_used_at").is_null());
  EXPECT_TRUE(items[1].at("last_used_at").is_string());
  EXPECT_TRUE(items[2].at("last_used_at").is_string());
  EXPECT_EQ(items[2].at("role"), "operator");
  EXPECT_FALSE(items[2].at("revoked").get<bool>());

  EXPECT_EQ(call_from(d, "GET", "/api/v1/rig", bearer("view-token")).status, 200);
  const std::string revoke = "/api/v1/tokens/" + std::to_string(view) + "/revoke";
  auto r = call_from(d, "POST", revoke, {{"authorization", "Bearer op-token"}, {"content-type", "application/json"}});
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_TRUE(json::parse(r.body).at("revoked").get<bool>());
  auto gone = call_from(d, "GET", "/api/v1/rig", bearer("view-token"));
  EXPECT_EQ(gone.status, 401);
  EXPECT_NE(json::parse(gone.body).at("detail").get<std::string>().find("revoked"), std::string::npos);
  EXPECT_EQ(call_from(d, "POST", revoke, {{"authorization", "Bearer op-token"}, {"content-type", "application/json"}}).status,
            200);  // again: a no-op
  EXPECT_EQ(call_from(d, "POST", "/api/v1/tokens/999/revoke",
                      {{"authorization", "Bearer op-token"}, {"content-type", "application/json"}})
                .status,
            404);
  const json audit = json::parse(call_from(d, "GET", "/api/v1/tokens/audit", bearer("op-token")).body).at("items");
  int revoked = 0, refused_revoked = 0;
  for (const auto& a : audit) {
    if (a.at("outcome") == "revoked") ++revoked;
    if (a.at("outcome") == "revoked_token" && a.at("token_id") == view) ++refused_revoked;
  }
  EXPECT_EQ(revoked, 1);
  EXPECT_EQ(refused_revoked, 1);
}

TEST(RouterEdge, ModelComputationsHaveStatedLimits) {
  DaemonFixture d;
  const json model = d.call_json("POST", "/api/v1/models", R"({"name":"paper","preset":"paper-rig"})");
  const std::string loc = "/api/v1/models/" + std::to_string(model.at("id").get<int>());
  struct Case {
    std::string query, parameter;
    double maximum;
  };
  for (const Case& c : {Case{"/campbell?points=401", "points", 400}, Case{"/campbell?points=2000", "points", 400},
                        Case{"/campbell?max_rpm=100000", "max_rpm", 30000}, Case{"/modes?count=65", "count", 64},
                        Case{"/modes?speed_rpm=30001", "speed_rpm", 30000}}) {
    auto r = d.call("GET", loc + c.query);
    ASSERT_EQ(r.status, 400) << c.query << " " << r.body;
    const json p = json::parse(r.body);
    EXPECT_EQ(p.at("parameter"), c.parameter);
    EXPECT_EQ(p.at("maximum").get<double>(), c.maximum) << c.query;
    EXPECT_NE(p.at("detail").get<std::string>().find(std::to_string(static_cast<int>(c.maximum))), std::string::npos);
  }
  EXPECT_EQ(d.call("GET", loc + "/modes?count=64&speed_rpm=30000").status, 200);
}

TEST(RouterEdge, HealthDoesNotWaitBehindADatabaseWrite) {
  DaemonFixture d;
  // A writer holds the database for up to 5 s (as a slow fsync would), unless released earlier.
  std::atomic<bool> in_transaction{false}, release{false}, written{false};
  std::thread writer([&] {
    d.store.db().transaction([&] {
      in_transaction = true;
      const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
      while (!release && std::chrono::steady_clock::now() < until) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    });
    written = true;
  });
  while (!in_transaction) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  const auto h = d.call("GET", "/api/v1/health");
  const bool answered_during_write = !written;  // false: health waited for the writer
  release = true;
  writer.join();
  EXPECT_TRUE(answered_during_write);
  EXPECT_EQ(h.status, 200);
  EXPECT_EQ(nlohmann::json::parse(h.body).at("database"), "ok");
}

TEST(RouterEdge, RoutesAreClassifiedIntoLanes) {
  Router router;
  auto lane_of = [&](const std::string& method, const std::string& target) {
    Request r;
    r.method = method;
    r.target = target;
    split_target(target, r.path, r.query);
    return router.lane(r);
  };
  for (const auto& [m, t] : std::vector<std::pair<std::string, std::string>>{
           {"GET", "/api/v1/models/1/campbell?points=400"}, {"GET", "/api/v1/models/1/modes"},
           {"POST", "/api/v1/runs"}, {"GET", "/api/v1/runs/4/result"},
           {"HEAD", "/api/v1/models/1/campbell"}})
    EXPECT_EQ(lane_of(m, t), Lane::kCompute) << m << " " << t;
  for (const auto& [m, t] : std::vector<std::pair<std::string, std::string>>{
           {"POST", "/api/v1/rig/commands"}, {"GET", "/api/v1/runs/4"}, {"POST", "/api/v1/runs/4/abort"},
           {"POST", "/api/v1/controllers/3/activate"},
           {"GET", "/index.html"}, {"GET", "/api/v1/nothing"}, {"DELETE", "/api/v1/models/1/campbell"}})
    EXPECT_EQ(lane_of(m, t), Lane::kControl) << m << " " << t;
  // Reads of in-memory state only: answered on the io thread.
  for (const auto& [m, t] : std::vector<std::pair<std::string, std::string>>{
           {"GET", "/api/v1/rig"}, {"HEAD", "/api/v1/rig"}, {"GET", "/api/v1/health"}, {"GET", "/api/v1/whoami"},
           {"GET", "/api/v1/openapi.json"}})
    EXPECT_EQ(lane_of(m, t), Lane::kInline) << m << " " << t;
}

// The route matcher compares segment by segment: a parameter needs a
// non-empty segment, and a trailing or doubled slash is another path.
TEST(RouterEdge, PatternsMatchWholeSegmentsOnly) {
  PathParams p;
  EXPECT_TRUE(match_pattern("/api/v1/runs/{id}/abort", "/api/v1/runs/42/abort", p));
  EXPECT_EQ(p.at("id"), "42");
  for (const char* path : {"/api/v1/runs//abort", "/api/v1/runs/42/abort/", "/api/v1/runs/42", "/api/v1/runs/42/abortx",
                           "/api/v1/runsx/42/abort", "api/v1/runs/42/abort", "/api/v1/runs/42/abort/more", ""}) {
    PathParams q;
    EXPECT_FALSE(match_pattern("/api/v1/runs/{id}/abort", path, q)) << path;
    EXPECT_TRUE(q.empty()) << path;
  }
  EXPECT_TRUE(match_pattern("/api/v1/health", "/api/v1/health", p));
  EXPECT_FALSE(match_pattern("/api/v1/health", "/api/v1/health/", p));
  EXPECT_FALSE(match_pattern("/api/v1/health", "/api/v1//health", p));
}

}  // namespace
}  // namespace amb::daemon
