// The design commands as the CLI and the daemon run them (app/codec/design_commands.hpp):
// the closed-loop Campbell diagram's mode shapes per plane and design-lqg's verdict.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "app/codec/design_commands.hpp"
#include "app/codec/model_json.hpp"
#include "numerics/model/fem.hpp"
#include "numerics/model/presets.hpp"

namespace amb::codec {
namespace {

using nlohmann::json;

// The first forward critical speed of the PID-levitated paper rig is the 1st
// bending mode: its plane amplitudes (AMB 1, disk, AMB 2) rank as those of the
// free-free 1st bending mode (undamped, no controller: an independent
// computation), where the disk sits near the antinode and the AMB planes near
// the nodes. The plane amplitudes are relative to the largest (exactly 1).
TEST(CampbellCl, EachCriticalSpeedReportsItsPlaneAmplitudes) {
  const auto out = run_design_command("campbell-cl", {{"preset", "paper-rig"}});
  const auto& c = out.at("campbell");
  ASSERT_EQ(c.at("monitor_planes_m").size(), 3u);
  const json* first = nullptr;
  for (const auto& s : c.at("critical_speeds")) {
    const auto a = s.at("plane_amplitude").get<std::vector<double>>();
    ASSERT_EQ(a.size(), 3u);
    EXPECT_DOUBLE_EQ(*std::max_element(a.begin(), a.end()), 1.0);
    if (!first && s.at("whirl") == "forward") first = &s;
  }
  ASSERT_NE(first, nullptr);
  const auto m = model::assemble(model::paper_rig());
  const auto ff = model::planar_modes(m, model::Boundary::kFreeFree);
  std::vector<double> ref;
  for (int n : m.monitor_nodes) ref.push_back(std::abs(ff.shapes(m.dof_x(n), 2)));  // 0, 1: rigid
  const auto a = first->at("plane_amplitude").get<std::vector<double>>();
  const auto rank = [](const std::vector<double>& v) {
    return std::max_element(v.begin(), v.end()) - v.begin();
  };
  EXPECT_EQ(rank(a), rank(ref));
  EXPECT_EQ(rank(a), 1);  // the disk
}

// design-lqg's verdict follows the reduced loop's own checks: accepted when
// stable and not in zone D, refused with a reason otherwise.
TEST(DesignLqg, TheVerdictFollowsTheReducedLoopsChecks) {
  const auto ok = run_design_command("design-lqg", {{"preset", "paper-rig"}, {"lqg", {{"preset", "LQG1"}}}});
  ASSERT_TRUE(ok.at("checks").at("stable").get<bool>());
  EXPECT_TRUE(ok.at("design").at("verdict").at("accepted").get<bool>());
  EXPECT_EQ(ok.at("design").at("controller_unstable_poles").get<int>(), 0);
  // Issue 19's example: sensors 20 mm outboard, a softer PID; LQG1's
  // full-order controller is unstable and its reduced loop too.
  json rotor = to_json(model::paper_rig());
  for (auto& a : rotor.at("ambs")) {
    const double z = a.at("actuator_position_m").get<double>();
    a["sensor_position_m"] = z + (z < 0.3 ? -0.02 : 0.02);
  }
  const json pid = {{"kp", 8000.0}, {"ki", 1e5}, {"kd", 8.0}, {"derivative_cutoff_hz", 2000.0}, {"output_limit", 2.0}};
  const auto bad = run_design_command("design-lqg", {{"rotor", rotor}, {"pid", {pid}}, {"lqg", {{"preset", "LQG1"}}}});
  EXPECT_GT(bad.at("design").at("controller_unstable_poles").get<int>(), 0);
  EXPECT_EQ(bad.at("design").at("reduced_order").get<int>(), 6);
  ASSERT_FALSE(bad.at("checks").at("stable").get<bool>());
  const auto& v = bad.at("design").at("verdict");
  EXPECT_FALSE(v.at("accepted").get<bool>());
  EXPECT_NE(v.at("reason").get<std::string>().find("unstable"), std::string::npos);
}

}  // namespace
}  // namespace amb::codec

namespace amb::codec {
namespace {

// A PID with measurement filters: the file keeps them (design-pid writes them,
// controller_from_json reads them back), the checks and the closed-loop
// Campbell diagram see them, and a filter the 10 kHz loop cannot run is
// refused with its pointer.
TEST(DesignPid, MeasurementFiltersAreDesignedStoredAndChecked) {
  const json plain = {{"kp", 8000.0}, {"ki", 1e5}, {"kd", 8.0}, {"derivative_cutoff_hz", 2000.0}, {"output_limit", 2.0}};
  json notched = plain;
  notched["filters"] = {{{"type", "notch"}, {"frequency_hz", 79.0}, {"damping", 0.2}, {"depth_db", 20.0}},
                        {{"type", "lowpass"}, {"frequency_hz", 1500.0}},
                        {{"type", "biquad"}, {"frequency_hz", 45.0}, {"damping", 0.2}, {"zero_frequency_hz", 60.0}}};
  const auto a = run_design_command("design-pid", {{"preset", "paper-rig"}, {"pid", {plain}}});
  const auto b = run_design_command("design-pid", {{"preset", "paper-rig"}, {"pid", {notched}}});
  const auto c = controller_from_json(b);  // design-pid answers with the controller file
  ASSERT_EQ(c.pid.size(), 2u);
  ASSERT_EQ(c.pid[1].filters.size(), 3u);
  EXPECT_EQ(c.pid[1].filters[0].type, control::FilterType::kNotch);
  EXPECT_DOUBLE_EQ(c.pid[1].filters[0].depth_db, 20.0);
  EXPECT_EQ(c.pid[1].filters[1].type, control::FilterType::kLowPass);
  EXPECT_DOUBLE_EQ(c.pid[1].filters[1].damping, std::sqrt(0.5));  // the documented default
  EXPECT_EQ(c.pid[1].filters[2].type, control::FilterType::kBiquad);
  EXPECT_DOUBLE_EQ(c.pid[1].filters[2].zero_frequency_hz, 60.0);
  EXPECT_DOUBLE_EQ(c.pid[1].filters[2].zero_damping, 0.2);  // default: the poles' damping
  EXPECT_EQ(to_json(c).at("pid"), b.at("pid"));  // round trip
  // The loop differs: the notch takes the PID's action away at 79 Hz.
  EXPECT_NE(a.at("checks").at("sensitivity").dump(), b.at("checks").at("sensitivity").dump());
  json bad = notched;
  bad["filters"][1]["frequency_hz"] = 6000.0;  // above the 5 kHz Nyquist frequency
  try {
    run_design_command("design-pid", {{"preset", "paper-rig"}, {"pid", {plain, bad}}});
    ADD_FAILURE() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/pid/1/filters/1/frequency_hz");
  }
}

}  // namespace
}  // namespace amb::codec
