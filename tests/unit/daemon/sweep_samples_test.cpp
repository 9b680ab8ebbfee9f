// A sweep through ambd's run manager: one SQLite row per sample
// (migrations/0005), and rows imported again add nothing.
#include "daemon/storage/sweep_samples.hpp"

#include <gtest/gtest.h>

#include <thread>

#include "daemon_fixture.hpp"

namespace amb::daemon {
namespace {

using nlohmann::json;
using test::DaemonFixture;

TEST(SweepSamples, ASweepRunStoresOneRowPerSampleAndReimportAddsNone) {
  DaemonFixture d;
  const json sweep = {{"base", {{"request", {{"preset", "paper-rig"}}}}},
                      {"parameters", {{{"pointer", "/request/loop/amplifier_bandwidth_hz"}, {"relative", true},
                                       {"distribution", {{"type", "uniform"}, {"low", 0.9}, {"high", 1.1}}}}}},
                      {"sampling", {{"method", "monte-carlo"}, {"samples", 6}}},
                      {"seed", 11}};
  const Response r = d.call("POST", "/api/v1/runs", json{{"kind", "sweep"}, {"params", sweep}}.dump(),
                            {{"content-type", "application/json"}});
  ASSERT_EQ(r.status, 202) << r.body;
  const auto id = json::parse(r.body).at("id").get<std::int64_t>();
  const std::string path = "/api/v1/runs/" + std::to_string(id);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (d.call_json("GET", path).at("state") != "completed" && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  const json run = d.call_json("GET", path);
  ASSERT_EQ(run.at("state"), "completed") << run.dump();
  EXPECT_EQ(d.call_json("GET", path + "/result").at("summary").at("rows"), 6);
  const auto rows = sweep_samples(d.store.db(), id);
  ASSERT_EQ(rows.size(), 6u);
  for (size_t i = 0; i < rows.size(); ++i) EXPECT_EQ(rows[i].at("sample_index"), i);
  for (const auto& row : rows) EXPECT_FALSE(insert_sweep_sample(d.store.db(), id, row));
  EXPECT_EQ(sweep_sample_count(d.store.db(), id), 6);
}

}  // namespace
}  // namespace amb::daemon
