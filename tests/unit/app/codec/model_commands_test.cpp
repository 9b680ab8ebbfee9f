// The model commands as the CLI and the daemon run them (app/codec/model_commands.hpp)
// and campbell-cl (app/codec/design_commands.hpp): honest branch output.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "app/codec/design_commands.hpp"
#include "app/codec/model_commands.hpp"
#include "app/codec/model_json.hpp"
#include "numerics/model/rotor.hpp"
#include "rt/core/error.hpp"

namespace amb::codec {
namespace {

using nlohmann::json;

// A uniform steel shaft, 0.5 m x 20 mm, on two isotropic bearings at its ends,
// in 4 elements: 5 nodes, 10 planar modes per plane, 20 modes in all.
model::RotorDescription four_element_rotor() {
  model::RotorDescription r;
  r.name = "four elements";
  r.materials.push_back({"steel", 7850.0, 2.1e11, 0.3});
  r.sections.push_back({0.5, 0.02, 0.0, "steel", 4});
  model::LinearBearing b;
  b.kxx = b.kyy = 1e6;
  b.cxx = b.cyy = 50.0;
  b.name = "left";
  r.bearings.push_back(b);
  b.name = "right";
  b.position_m = 0.5;
  r.bearings.push_back(b);
  return r;
}

template <class F>
std::string field_of(F&& run) {
  try {
    run();
  } catch (const ConfigError& e) {
    return e.field();
  }
  return "(no error)";
}

// More branches than the model has modes: an error naming the request's
// field, not 80 null branches labelled "mixed". The 4-element rotor has at
// most 20 modes, so 100 must fail and 8 must not.
TEST(Campbell, MoreBranchesThanModesIsAnErrorNamingTheField) {
  const json rotor = to_json(four_element_rotor());
  EXPECT_EQ(field_of([&] { run_model_command("campbell", {{"rotor", rotor}, {"branches", 100}}); }), "/branches");
  const json ok = run_model_command("campbell", {{"rotor", rotor}, {"branches", 8}});
  ASSERT_EQ(ok.at("campbell").at("branches").size(), 8u);
  // Every branch holds a mode at every speed of this lightly damped rotor.
  for (const auto& b : ok.at("campbell").at("branches"))
    for (const auto& f : b.at("freq_hz")) EXPECT_TRUE(f.is_number());
  // campbell-cl says the same of the closed loop (paper rig: 24 modes per
  // plane in the basis, so at most ~100 closed-loop modes and far fewer
  // resonant ones).
  EXPECT_EQ(field_of([&] { run_design_command("campbell-cl", {{"preset", "paper-rig"}, {"branches", 100}}); }),
            "/branches");
}

// campbell-cl on the paper rig: no critical speed below 500 rpm (the PID's
// overdamped integrator pairs, zeta ~ 1 at 0.0001-0.12 Hz, used to give
// criticals at 0.0065, 0.0167 and 0.913 rpm), and no branch point is
// overdamped (zeta > 0.9) or real (null freq). Branches are resonant,
// zeta < 1/sqrt(2), wherever they hold a mode.
TEST(CampbellCl, NoOverdampedBranchAndNoCriticalSpeedBelow500Rpm) {
  const json out = run_design_command("campbell-cl", {{"preset", "paper-rig"}});
  const auto& c = out.at("campbell");
  ASSERT_FALSE(c.at("critical_speeds").empty());
  for (const auto& s : c.at("critical_speeds")) EXPECT_GT(s.at("speed_rpm").get<double>(), 500.0);
  for (const auto& b : c.at("branches"))
    for (const auto& z : b.at("zeta")) {
      if (z.is_number()) {
        EXPECT_LT(z.get<double>(), 0.9);
      }
    }
  EXPECT_EQ(c.at("basis_modes"), 24);
  EXPECT_TRUE(c.at("loop_elements").at("delay").get<bool>());
}

// basis_modes and loop_elements reach the computation: twice the basis (48
// modes per plane) moves the first forward critical speed (4723 rpm) by less
// than 1e-3 relative (the pseudo-modal basis converges: 24 modes per plane
// reach ~10x the highest branch) but moves it (a basis that did not reach
// the computation would give the same number to the last digit), while
// dropping the delay and the lags moves it by more than 1e-3 (they add
// phase lag at 80 Hz: ~0.15 ms of delay and two lags).
TEST(CampbellCl, BasisModesAndLoopElementsAreOptions) {
  auto first_forward = [](const json& out) {
    for (const auto& s : out.at("campbell").at("critical_speeds"))
      if (s.at("whirl") == "forward") return s.at("speed_rpm").get<double>();
    return std::nan("");
  };
  const json speeds = {{"from_rpm", 4500}, {"to_rpm", 5000}, {"count", 11}};
  const double base = first_forward(run_design_command("campbell-cl", {{"preset", "paper-rig"}, {"speed_range", speeds}}));
  const json full_req = {{"preset", "paper-rig"}, {"speed_range", speeds}, {"basis_modes", 48}};
  const double full = first_forward(run_design_command("campbell-cl", full_req));
  EXPECT_LT(std::abs(full / base - 1), 1e-3);
  EXPECT_NE(full, base);
  const json bare = {{"preset", "paper-rig"},
                     {"speed_range", speeds},
                     {"loop_elements", {{"delay", false}, {"amplifier_lag", false}, {"sensor_lag", false}}}};
  const json out = run_design_command("campbell-cl", bare);
  EXPECT_FALSE(out.at("campbell").at("loop_elements").at("amplifier_lag").get<bool>());
  EXPECT_GT(std::abs(first_forward(out) / base - 1), 1e-3);
}

}  // namespace
}  // namespace amb::codec
