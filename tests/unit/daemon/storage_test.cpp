#include "daemon/storage/store.hpp"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <chrono>
#include <map>
#include <string_view>
#include <thread>

#include "daemon_fixture.hpp"

namespace amb::daemon {

const std::map<std::string, std::string_view>& embedded_migrations();

namespace {

using nlohmann::json;

TEST(Storage, MigratesToTheNewestSchemaWithDurablePragmas) {
  Store s(test::temp_db_path("migrate"));
  EXPECT_EQ(s.db().user_version(), Database::known_schema_version());
  EXPECT_GE(Database::known_schema_version(), 1);
  EXPECT_EQ(s.db().query("PRAGMA journal_mode").front().values.at("journal_mode"), "wal");
  EXPECT_EQ(s.db().query("PRAGMA foreign_keys").front().values.at("foreign_keys"), 1);
  EXPECT_EQ(s.db().query("PRAGMA synchronous").front().values.at("synchronous"), 2);  // FULL
  EXPECT_EQ(s.db().integrity_check(), "ok");
  for (const char* t : {"models", "controllers", "runs", "run_events", "run_points", "sample_chunks", "tokens",
                        "idempotency_keys"})
    EXPECT_EQ(s.db().query("SELECT name FROM sqlite_master WHERE type='table' AND name=?", {std::string(t)}).size(), 1u)
        << t;
}

TEST(Storage, ReopeningAppliesNothingTwiceAndANewerSchemaIsRefused) {
  const auto path = test::temp_db_path("newer");
  { Store s(path); }
  { Store s(path); EXPECT_EQ(s.db().user_version(), Database::known_schema_version()); }
  { Store s(path); s.db().exec("PRAGMA user_version = 999"); }
  EXPECT_THROW(Store s(path), SchemaTooNew);
}

TEST(Storage, ForeignKeysAreEnforced) {
  Store s(test::temp_db_path("fk"));
  EXPECT_THROW(s.insert_point(12345, 0, json{{"a", 1}}), StorageError);
}

TEST(Storage, RunsLeftRunningBecomeInterrupted) {
  Store s(test::temp_db_path("interrupt"));
  Store::NewRun nr{"rig", {{"kind", "rig"}}, json::object(), json::object(), {}, {}, {}};
  const auto a = s.insert_run(nr), b = s.insert_run(nr), c = s.insert_run(nr);
  s.set_run_started(a);
  s.set_run_finished(c, "completed", json{{"x", 1}}, std::nullopt);
  EXPECT_EQ(s.mark_interrupted(), 2);
  EXPECT_EQ(s.run(a)->at("state"), "interrupted");
  EXPECT_EQ(s.run(b)->at("state"), "interrupted");
  EXPECT_EQ(s.run(c)->at("state"), "completed");
  EXPECT_TRUE(s.run(a)->contains("error"));
  // Nobody saw them finish: no finished_at, no ETA; the last heartbeat says
  // until when the running one was alive (the queued one never started).
  const json ra = *s.run(a), rb = *s.run(b);
  EXPECT_TRUE(ra.at("finished_at").is_null()) << ra.dump();
  EXPECT_TRUE(ra.at("progress").at("eta_s").is_null());
  ASSERT_TRUE(ra.at("last_heartbeat_at").is_string());
  EXPECT_EQ(ra.at("last_heartbeat_at"), ra.at("started_at"));
  EXPECT_NE(ra.at("error").at("detail").get<std::string>().find("last heartbeat at"), std::string::npos);
  EXPECT_EQ(ra.at("error").at("last_heartbeat_at"), ra.at("last_heartbeat_at"));
  EXPECT_TRUE(rb.at("last_heartbeat_at").is_null());
  EXPECT_TRUE(rb.at("finished_at").is_null());
}

TEST(Storage, HeartbeatsAndEtaBelongToRunningRuns) {
  Store s(test::temp_db_path("heartbeat"));
  Store::NewRun nr{"rig", {{"kind", "rig"}}, json::object(), json::object(), {}, {}, {}};
  const auto a = s.insert_run(nr), b = s.insert_run(nr);
  s.set_run_started(a);
  s.set_run_progress(a, 1, 4, 30.0);
  const std::string first = s.run(a)->at("last_heartbeat_at").get<std::string>();
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  s.set_heartbeat({a, b});
  EXPECT_GT(s.run(a)->at("last_heartbeat_at").get<std::string>(), first);
  EXPECT_TRUE(s.run(b)->at("last_heartbeat_at").is_null());  // queued: not running, no heartbeat
  EXPECT_EQ(s.run(a)->at("progress").at("eta_s"), 30.0);
  s.set_run_finished(a, "aborted", std::nullopt, json{{"detail", "x"}});
  EXPECT_TRUE(s.run(a)->at("progress").at("eta_s").is_null());
}

// Runs interrupted under schema 1 got the restart time as finished_at and
// kept their ETA; migration 0004 empties both and takes their newest event
// as the last heartbeat.
TEST(Storage, Migration4FixesRunsInterruptedUnderSchema1) {
  const auto path = test::temp_db_path("schema1");
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
    const std::string init(embedded_migrations().at("0001_init.sql"));
    ASSERT_EQ(sqlite3_exec(db, init.c_str(), nullptr, nullptr, nullptr), SQLITE_OK);
    const char* old_rows =
        "INSERT INTO runs(id, kind, state, request, params, created_at, started_at, finished_at, eta_s, provenance) "
        "VALUES (1, 'frf', 'interrupted', '{}', 'null', '2024-01-01T00:00:00.000Z', '2024-01-01T00:00:01.000Z', "
        "'2024-01-02T09:00:00.000Z', 12.5, '{}');"
        "INSERT INTO run_events(run_id, t, type, data) VALUES (1, '2024-01-01T00:00:07.300Z', 'heartbeat', '{}');"
        "PRAGMA user_version = 1;";
    ASSERT_EQ(sqlite3_exec(db, old_rows, nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(db);
  }
  Store s(path);
  const json r = *s.run(1);
  EXPECT_TRUE(r.at("finished_at").is_null()) << r.dump();
  EXPECT_TRUE(r.at("progress").at("eta_s").is_null());
  EXPECT_EQ(r.at("last_heartbeat_at"), "2024-01-01T00:00:07.300Z");
}

TEST(Storage, PointsPageInOrderWithCursor) {
  Store s(test::temp_db_path("points"));
  const auto id = s.insert_run({"frf", {{"kind", "frf"}}, json::object(), json::object(), {}, {}, {}});
  for (int i = 0; i < 7; ++i) s.insert_point(id, i, json{{"index", i}});
  auto p1 = s.points(id, std::nullopt, 3);
  ASSERT_EQ(p1.items.size(), 3u);
  ASSERT_TRUE(p1.next_cursor);
  auto p2 = s.points(id, p1.next_cursor, 3);
  auto p3 = s.points(id, p2.next_cursor, 3);
  EXPECT_EQ(p2.items.front().at("row").at("index"), 3);
  ASSERT_EQ(p3.items.size(), 1u);
  EXPECT_EQ(p3.items.front().at("seq"), 6);
  EXPECT_FALSE(p3.next_cursor);
}

TEST(Storage, SampleChunksRoundTripAsFloat32) {
  Store s(test::temp_db_path("samples"));
  const auto id = s.insert_run({"record", {{"kind", "record"}}, json::object(), json::object(), {}, {}, {}});
  s.insert_sample_chunk(id, 0, 2, 3, 1.5, {0.f, 1.f, 0.1f, 2.f, 0.2f, 3.f});
  auto c = s.sample_chunks(id);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0].channels, 2);
  EXPECT_EQ(c[0].samples, 3);
  EXPECT_DOUBLE_EQ(c[0].t0_s, 1.5);
  EXPECT_FLOAT_EQ(c[0].data[5], 3.f);
}

TEST(Storage, TokensStoreOnlyHashes) {
  Store s(test::temp_db_path("tokens"));
  s.insert_token(hash_hex("secret"), "viewer");
  EXPECT_EQ(s.token_role(hash_hex("secret")).value_or(""), "viewer");
  EXPECT_FALSE(s.token_role(hash_hex("other")));
  EXPECT_TRUE(s.db().query("SELECT * FROM tokens WHERE hash = 'secret'").empty());
  EXPECT_EQ(hash_hex("secret").size(), 64u);
}

}  // namespace
}  // namespace amb::daemon
