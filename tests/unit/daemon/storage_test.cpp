#include "daemon/storage/store.hpp"

#include <gtest/gtest.h>

#include "daemon_fixture.hpp"

namespace amb::daemon {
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
