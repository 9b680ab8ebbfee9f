// `amb update` as the CLI and the daemon run it (app/codec/calibration_json.hpp):
// the issue-19 must-show through JSON, the paper's impulse-test update
// unchanged, undetermined parameters and errors with JSON pointers.
#include <gtest/gtest.h>

#include <cmath>

#include "app/codec/design_commands.hpp"
#include "app/codec/model_commands.hpp"
#include "app/codec/model_json.hpp"
#include "app/codec/runs.hpp"
#include "numerics/model/presets.hpp"
#include "numerics/model/updating.hpp"
#include "rt/core/error.hpp"

namespace amb::codec {
namespace {

using nlohmann::json;

std::string field_of(const std::string& cmd, const json& req) {
  try {
    run_model_command(cmd, req);
  } catch (const ConfigError& e) {
    return e.field();
  }
  return "(no error)";
}

// Must-show through the JSON path: the "measured" critical speeds come from
// `campbell-cl` (the design command, a different code path) on the rig whose
// AMB 2 sensor sits 15 mm inboard of the preset's (440 vs 455 mm); `update`
// starts from the preset and must land within 2 mm of 440 mm.
TEST(UpdateCommand, RecoversTheSensorOffsetFromCriticalSpeedsThroughJson) {
  auto truth = model::paper_rig();
  truth.ambs[1].sensor_position_m = 0.440;
  const json camp = run_design_command(
      "campbell-cl", {{"rotor", to_json(truth)}, {"speed_range", {{"from_rpm", 0}, {"to_rpm", 9000}, {"count", 181}}}});
  json meas = json::array();
  for (const auto& cs : camp.at("campbell").at("critical_speeds"))
    if (cs.at("whirl") == "forward")
      meas.push_back({{"kind", "critical_speed"}, {"index", meas.size() + 1}, {"speed_rpm", cs.at("speed_rpm")},
                      {"sigma", 10.0}});
  ASSERT_EQ(meas.size(), 3u);
  const json req = {{"preset", "paper-rig"},
                    {"parameters", {{{"path", "/ambs/1/sensor_position_m"}, {"lower", 0.42}, {"upper", 0.46}}}},
                    {"measurements", meas}};
  // The daemon's run kind accepts the same request at prepare time.
  EXPECT_NO_THROW((void)find_run_kind("update")->prepare(req));
  const json out = run_model_command("update", req).at("update");
  const json& p = out.at("parameters").at(0);
  EXPECT_NEAR(p.at("value").get<double>(), 0.440, 2e-3);
  EXPECT_EQ(p.at("scale"), "linear");
  EXPECT_TRUE(p.at("determined").get<bool>());
  ASSERT_TRUE(p.contains("ci95") && p.contains("std_error") && p.contains("std_error_stated"));
  EXPECT_TRUE(out.at("identifiability").at("undetermined_parameters").empty());
  EXPECT_EQ(out.at("statistics").at("variance_source"), "residuals");
  EXPECT_EQ(out.at("measurements").size(), 3u);
  std::printf("%s\n", p.dump().c_str());
}

// The paper's impulse-test update (preset, no parameters or measurements)
// keeps its fields and lands on update_model's values: same parametrisation
// (log), same residuals; 1e-4 relative as the preset test allows for the
// finite-difference Jacobian. Four parameters, four frequencies, weights only:
// no standard errors, as before.
TEST(UpdateCommand, ImpulseTestUpdateIsUnchanged) {
  const json out = run_model_command("update", {{"preset", "paper-rig-nominal"}}).at("update");
  const auto old = model::update_model(model::paper_rig_nominal(), model::paper_update_parameters(),
                                       model::paper_impulse_test());
  ASSERT_EQ(out.at("parameters").size(), old.paths.size());
  for (size_t k = 0; k < old.paths.size(); ++k) {
    const json& p = out.at("parameters").at(k);
    EXPECT_EQ(p.at("path"), old.paths[k]);
    EXPECT_NEAR(p.at("value").get<double>() / old.values[k], 1.0, 1e-4) << old.paths[k];
    EXPECT_FALSE(p.contains("std_error"));
  }
  ASSERT_EQ(out.at("modes").size(), 4u);
  for (const auto& m : out.at("modes")) EXPECT_LT(std::abs(m.at("updated_error_pct").get<double>()), 0.5);
  for (const char* k : {"iterations", "initial_cost", "final_cost", "updated_rotor"}) EXPECT_TRUE(out.contains(k)) << k;
}

// Two parameters, one frequency: both reported undetermined, no interval.
TEST(UpdateCommand, ReportsWhatTheDataCannotDetermine) {
  const json out = run_model_command("update", {{"preset", "paper-rig"},
                                                {"parameters", {{{"path", "/sleeves/0/effective_diameter_m"}},
                                                                {{"path", "/sleeves/1/effective_diameter_m"}}}},
                                                {"measured", {{{"mode", 1}, {"freq_hz", 76.0}, {"sigma", 0.5}}}}})
                       .at("update");
  EXPECT_EQ(out.at("identifiability").at("undetermined_parameters").size(), 2u);
  EXPECT_EQ(out.at("identifiability").at("undetermined").size(), 1u);
  for (const auto& p : out.at("parameters")) {
    EXPECT_FALSE(p.at("determined").get<bool>());
    EXPECT_FALSE(p.contains("ci95"));
  }
  std::printf("%s\n", out.at("identifiability").dump().c_str());
}

TEST(UpdateCommand, BadRequestsNameTheField) {
  const json pos = {{"path", "/ambs/1/sensor_position_m"}, {"lower", 0.42}, {"upper", 0.46}};
  const json crit = {{"kind", "critical_speed"}, {"speed_rpm", 5000}};
  EXPECT_EQ(field_of("update", {{"preset", "paper-rig"}, {"parameters", {{{"path", "/ambs/1/colour"}}}},
                                {"measurements", {crit}}}),
            "/parameters/0/path");
  EXPECT_EQ(field_of("update", {{"preset", "paper-rig"}, {"parameters", {pos}}, {"measurements", {crit}},
                                {"pid", {{{"kp", 1e4}, {"ki", 1e5}, {"kd", 16}}, {{"kp", 1e4}, {"ki", 1e5}, {"kd", 16}},
                                         {{"kp", 1e4}, {"ki", 1e5}, {"kd", 16}}}}}),
            "/pid");
  EXPECT_EQ(field_of("update", {{"preset", "paper-rig"}, {"parameters", {pos}},
                                {"measurements", {{{"kind", "amplitude_ratio"}, {"speed_rpm", 4700}, {"plane", "hub"},
                                                   {"reference_plane", 0}, {"ratio", 2}}}}}),
            "/measurements/0/plane");
  EXPECT_EQ(field_of("update", {{"preset", "paper-rig"}, {"parameters", {pos}},
                                {"measurements", {{{"kind", "frf"}, {"freq_hz", 50}, {"output", 7}, {"input", 0},
                                                   {"magnitude", 1e-6}}}}}),
            "/measurements/0");
  // The run kind refuses at prepare, before any fitting.
  EXPECT_THROW((void)find_run_kind("update")->prepare(
                   {{"preset", "paper-rig"}, {"parameters", {{{"path", "/nope"}}}}, {"measurements", {crit}}}),
               ConfigError);
}

}  // namespace
}  // namespace amb::codec
