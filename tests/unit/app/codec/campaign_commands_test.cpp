// The frf run kind resumed from an interrupted run's committed rows
// (request "resume"): it hands the kept rows out first, measures only the
// rest, and its result equals the uninterrupted run's, entry for entry; rows
// of another campaign are refused.
#include "app/codec/campaign_commands.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "rt/core/error.hpp"

namespace amb::codec {
namespace {

using nlohmann::json;

json small_frf_request() {
  return {{"preset", "paper-rig"},
          {"frequencies", {{"start_hz", 5}, {"stop_hz", 300}, {"count", 7}}},
          {"record_samples", 3000},
          {"discard_samples", 1000},
          {"pause_samples", 500},
          {"threads", 2},
          {"seed", 3},
          {"include_nominal_model", false},
          {"rig", {{"kx_scale", 1.12}, {"ki_scale", 0.93}, {"delay_s", 150e-6}, {"noise_rms_m", 0.5e-6}, {"seed", 1}}}};
}

struct Recorded {
  json result;
  std::vector<json> rows;
  std::vector<double> done;
};

Recorded run(const json& req) {
  Recorded r;
  RunContext ctx;
  ctx.point = [&](const json& row) { r.rows.push_back(row); };
  ctx.progress = [&](double done, double) { r.done.push_back(done); };
  r.result = run_frf(req, ctx);
  return r;
}

TEST(CampaignCommands, ResumedFrfEqualsTheUninterruptedOne) {
  const Recorded full = run(small_frf_request());
  ASSERT_EQ(full.rows.size(), 7u);
  json req = small_frf_request();
  req["resume"] = {{"points", json::array({full.rows[0], full.rows[1], full.rows[2]})}};  // as an interrupted run committed them
  const Recorded resumed = run(req);
  // Every row of the resumed run, kept first, then measured: the same rows.
  ASSERT_EQ(resumed.rows.size(), 7u);
  for (size_t k = 0; k < 7; ++k) EXPECT_EQ(resumed.rows[k], full.rows[k]) << "row " << k;
  ASSERT_FALSE(resumed.done.empty());
  EXPECT_EQ(resumed.done[1], 3.0);  // the kept points count as done at once
  for (const char* key : {"frequencies_hz", "G_re", "G_im", "coherence", "std_error", "max_abs_y_um", "ticks",
                          "rig_time_s", "record", "method", "rig"})
    EXPECT_EQ(resumed.result.at(key), full.result.at(key)) << key;
  EXPECT_EQ(resumed.result.at("resumed").at("points_kept"), 3);
  EXPECT_EQ(resumed.result.at("resumed").at("points_measured"), 4);
  EXPECT_FALSE(full.result.contains("resumed"));
}

TEST(CampaignCommands, ResumeRefusesRowsOfAnotherCampaign) {
  const Recorded full = run(small_frf_request());
  auto refused = [&](json row) {
    json req = small_frf_request();
    req["resume"] = {{"points", json::array({std::move(row)})}};
    try {
      run_frf(req, RunContext{});
    } catch (const ConfigError& e) {
      return e.field();
    }
    return std::string("accepted");
  };
  json moved = full.rows[1];
  moved["index"] = 2;  // frequency of point 1 under index 2
  EXPECT_EQ(refused(moved), "/resume/points/0/frequency_hz");
  json beyond = full.rows[1];
  beyond["index"] = 7;
  EXPECT_EQ(refused(beyond), "/resume/points/0/index");
  json partial = full.rows[1];
  partial.erase("G_im");
  EXPECT_EQ(refused(partial), "/resume/points/0/G_im");
  json twice = small_frf_request();
  twice["resume"] = {{"points", json::array({full.rows[1], full.rows[1]})}};
  EXPECT_THROW(run_frf(twice, RunContext{}), ConfigError);
}

}  // namespace
}  // namespace amb::codec
