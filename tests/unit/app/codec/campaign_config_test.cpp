// Checks across a campaign request's fields (app/codec/campaign_config.hpp):
// each conflict is refused with the pointer of a field the client sent,
// never a default it did not write, and a sound request passes.
#include "app/codec/campaign_config.hpp"

#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "rt/core/error.hpp"
#include "app/codec/runs.hpp"

namespace amb::codec {
namespace {

using nlohmann::json;

/// The pointer a check refuses `req` with, "accepted" when it passes.
std::string refused(const std::function<void(const json&)>& check, const json& req, std::string* detail = nullptr) {
  try {
    check(req);
  } catch (const ConfigError& e) {
    if (detail) *detail = e.detail();
    return e.field();
  }
  return "accepted";
}

TEST(CampaignConfig, RunupTopSpeedMustExceedTheLowSpeedRow) {
  std::string detail;
  // The case: max_rpm 800 against the default 900 rpm low-speed row.
  EXPECT_EQ(refused(check_runup_request, {{"max_rpm", 800}}, &detail), "/max_rpm");
  EXPECT_NE(detail.find("900"), std::string::npos) << detail;
  EXPECT_NE(detail.find("default"), std::string::npos) << detail;
  EXPECT_EQ(refused(check_runup_request, {{"max_rpm", 900}}), "/max_rpm");  // must exceed, not reach
  EXPECT_EQ(refused(check_runup_request, {{"low_speed_rpm", 12000}}), "/low_speed_rpm");
  EXPECT_EQ(refused(check_runup_request, {{"max_rpm", 3000}, {"low_speed_rpm", 3000}}), "/max_rpm");
  EXPECT_EQ(refused(check_runup_request, {{"speed_steps_rpm", {300, 600}}}), "/speed_steps_rpm");
  EXPECT_EQ(refused(check_runup_request, json::object()), "accepted");
  EXPECT_EQ(refused(check_runup_request, {{"max_rpm", 3000}, {"accel_rpm_s", 500}}), "accepted");
  EXPECT_EQ(refused(check_runup_request, {{"max_rpm", 800}, {"low_speed_rpm", 500}}), "accepted");
}

TEST(CampaignConfig, RunupTable3SpeedsWithinTheRun) {
  EXPECT_EQ(refused(check_runup_request, {{"table3_at_rpm", {1e9}}}), "/table3_at_rpm/0");
  EXPECT_EQ(refused(check_runup_request, {{"max_rpm", 5000}, {"table3_at_rpm", {3000, 9000}}}), "/table3_at_rpm/1");
  EXPECT_EQ(refused(check_runup_request, {{"max_rpm", 5000}, {"table3_at_rpm", {3000, 5000}}}), "accepted");
  EXPECT_EQ(refused(check_runup_request, {{"op_min_rpm", 9000}, {"op_max_rpm", 8000}}), "/op_min_rpm");
  EXPECT_EQ(refused(check_runup_request, {{"op_max_rpm", 5000}}), "accepted");  // op_min defaults to 0.8 of it
}

TEST(CampaignConfig, StepTestRecordCoversTheStep) {
  EXPECT_EQ(refused(check_step_test_request, {{"t_on_s", 1.0}}), "/t_on_s");  // default duration 0.6 s
  EXPECT_EQ(refused(check_step_test_request, {{"duration_s", 0.05}}), "/duration_s");
  EXPECT_EQ(refused(check_step_test_request, {{"t_on_s", 1.0}, {"duration_s", 2.0}}), "accepted");
  EXPECT_EQ(refused(check_step_test_request, {{"force_n", 0}}), "/force_n");  // campaign::validate still applies
}

TEST(CampaignConfig, FrfRecordsAndGrid) {
  EXPECT_EQ(refused(check_frf_request, {{"discard_samples", 20000}}), "/discard_samples");  // default record 11,000
  EXPECT_EQ(refused(check_frf_request, {{"record_samples", 900}}), "/record_samples");     // default discard 2,000
  EXPECT_EQ(refused(check_frf_request, {{"frequencies", {{"start_hz", 800}}}}), "/frequencies/start_hz");  // stop 721
  EXPECT_EQ(refused(check_frf_request, {{"frequencies", {{"stop_hz", 6000}}}}), "/frequencies/stop_hz");   // Nyquist 5 kHz
  EXPECT_EQ(refused(check_frf_request, {{"frequencies", {{"count", 5}}}, {"frequencies_hz", {10}}}), "/frequencies");
  EXPECT_EQ(refused(check_frf_request, {{"frequencies_hz", {10, 6000}}}), "/frequencies_hz/1");
  EXPECT_EQ(refused(check_frf_request, {{"amplitude_A", 5.0}}), "/amplitude_A");
  EXPECT_EQ(refused(check_frf_request, {{"frequencies", {{"start_hz", 20}, {"stop_hz", 200}, {"count", 3}}}}), "accepted");
  EXPECT_EQ(refused(check_frf_request, {{"frequencies", {{"start_hz", 20}, {"count", 1}}}}), "accepted");
}

TEST(CampaignConfig, ValidationNeedsSomethingToFitAndAMeasuredFrf) {
  EXPECT_EQ(refused(check_validation_request, {{"measured", json::object()},
                                               {"fit", {{"kx", false}, {"ki", false}, {"delay", false}}}}),
            "/fit");
  EXPECT_EQ(refused(check_validation_request, json::object()), "/measured");
  EXPECT_EQ(refused(check_validation_request, {{"measured", json::object()}, {"fit", {{"delay", false}}}}), "accepted");
}

TEST(CampaignConfig, PaperOverridesAreCheckedAsTheirOwnRequests) {
  EXPECT_EQ(refused(check_paper_request, {{"runup", {{"max_rpm", 800}}}}), "/runup/max_rpm");
  EXPECT_EQ(refused(check_paper_request, {{"frf", {{"record_samples", 900}}}}), "/frf/record_samples");
  EXPECT_EQ(refused(check_paper_request, {{"step", {{"t_on_s", 1.0}}}}), "/step/t_on_s");
  EXPECT_EQ(refused(check_paper_request, {{"runup", {{"max_rpm", "fast"}}}}), "/runup/max_rpm");  // its schema
  EXPECT_EQ(refused(check_paper_request, {{"runup", {{"max_rpm", 3000}}}}), "accepted");
}

TEST(CampaignConfig, TheRegistryCarriesTheChecks) {
  for (const char* k : {"frf", "runup", "step-test", "validation", "paper"}) {
    const RunKind* kind = find_run_kind(k);
    ASSERT_NE(kind, nullptr) << k;
    EXPECT_TRUE(static_cast<bool>(kind->check)) << k;
  }
  EXPECT_EQ(refused(find_run_kind("runup")->check, {{"max_rpm", 800}}), "/max_rpm");
}

}  // namespace
}  // namespace amb::codec
