// Frequency-tabulated bearing and AMB-equivalent coefficients in the rotor
// JSON (schema/rotor.schema.json, app/codec/model_json.cpp) and the model
// commands' "coefficients" option (app/codec/model_commands.cpp).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "app/codec/model_commands.hpp"
#include "app/codec/model_json.hpp"
#include "numerics/model/fem.hpp"
#include "rt/core/error.hpp"

namespace amb::codec {
namespace {

using nlohmann::json;

// A 0.5 m x 20 mm shaft on two bearings; the left one tabulated in rpm
// (kxx and cxx arrays, kyy a constant), the AMB-like right one in rad/s.
json tabulated_rotor() {
  return json::parse(R"({
    "materials": [{"name": "steel", "density_kg_m3": 7850, "youngs_modulus_pa": 2.1e11, "poisson_ratio": 0.3}],
    "sections": [{"length_m": 0.5, "outer_diameter_m": 0.02, "material": "steel", "elements": 6}],
    "bearings": [
      {"position_m": 0.0, "frequency_rpm": [0, 6000, 12000], "kxx": [1e6, 2e6, 3e6], "kyy": 1.5e6,
       "cxx": [60, 50, 40], "cyy": 55},
      {"position_m": 0.5, "frequency_rad_s": [0, 1000], "kxx": [1e6, 1.4e6], "kyy": [1e6, 1.4e6],
       "cxx": 50, "cyy": 50, "interpolation": "pchip"}]
  })");
}

std::string field_of(const json& rotor) {
  try {
    (void)rotor_from_json(rotor, "/rotor");
  } catch (const ConfigError& e) {
    return e.field();
  }
  return "(no error)";
}

TEST(RotorJsonTables, BadTablesAreNamedByPointer) {
  json r = tabulated_rotor();
  EXPECT_EQ(field_of(r), "(no error)");
  r["bearings"][0]["frequency_rpm"] = {0, 12000, 6000};
  EXPECT_EQ(field_of(r), "/rotor/bearings/0/frequency_rpm/2");  // not ascending
  r = tabulated_rotor();
  r["bearings"][0]["frequency_rpm"] = {-10, 6000, 12000};
  EXPECT_EQ(field_of(r), "/rotor/bearings/0/frequency_rpm/0");  // negative
  r = tabulated_rotor();
  r["bearings"][1]["frequency_rad_s"] = {0};
  r["bearings"][1]["kxx"] = {1e6};
  r["bearings"][1]["kyy"] = {1e6};
  EXPECT_EQ(field_of(r), "/rotor/bearings/1/frequency_rad_s");  // fewer than 2 points
  r = tabulated_rotor();
  r["bearings"][0]["cxx"] = {60, 50};
  EXPECT_EQ(field_of(r), "/rotor/bearings/0/cxx");  // length differs from the frequencies'
  r = tabulated_rotor();
  r["bearings"][0].erase("frequency_rpm");
  EXPECT_EQ(field_of(r), "/rotor/bearings/0/kxx");  // an array with no frequencies
  r = tabulated_rotor();
  r["bearings"][0]["frequency_rad_s"] = {0, 1, 2};
  EXPECT_EQ(field_of(r), "/rotor/bearings/0/frequency_rpm");  // both units
  r = tabulated_rotor();
  r["bearings"][0]["interpolation"] = "cubic";
  EXPECT_EQ(field_of(r), "/rotor/bearings/0/interpolation");
}

TEST(RotorJsonTables, AmbEquivalentTablesAreReadAndChecked) {
  json r = tabulated_rotor();
  r["ambs"] = json::parse(R"([{"actuator_position_m": 0.25, "sensor_position_m": 0.25, "kx_n_m": 1e5, "ki_n_a": 20,
      "equivalent_frequency_rpm": [0, 3000, 9000], "equivalent_stiffness_n_m": [2e5, -1e4, 3e5],
      "equivalent_damping_ns_m": [100, 80, -5]}])");
  const auto rotor = rotor_from_json(r, "/rotor");
  ASSERT_TRUE(rotor.ambs[0].equivalent_table.has_value());
  const auto m = model::assemble(rotor);
  // At 1,500 rpm, halfway between the first two points: (2e5 - 1e4)/2 and 90.
  const int x = m.dof_x(m.amb_actuator_nodes[0]);
  const double w = rpm_to_rad_s(1500.0);
  const double k_rest = (m.K(model::Boundary::kSupported) - m.K_amb_equivalent)(x, x);
  EXPECT_NEAR(m.K(model::Boundary::kSupported, w)(x, x) - k_rest, 0.5 * (2e5 - 1e4), 1e-6);
  EXPECT_NEAR(m.C(model::Boundary::kSupported, w)(x, x) - (m.C(model::Boundary::kSupported) - m.C_amb_equivalent)(x, x),
              90.0, 1e-9);
  // Levitated, the equivalent bearing is not part of the model at any
  // frequency (the bearings' tables still are, at their own nodes).
  EXPECT_EQ(m.K(model::Boundary::kAmbLevitated, w)(x, x), m.K(model::Boundary::kAmbLevitated)(x, x));
  EXPECT_EQ(m.C(model::Boundary::kAmbLevitated, w)(x, x), m.C(model::Boundary::kAmbLevitated)(x, x));
  r["ambs"][0]["equivalent_frequency_rpm"] = {0, 3000, 3000};
  EXPECT_EQ(field_of(r), "/rotor/ambs/0/equivalent_frequency_rpm/2");
  r["ambs"][0]["equivalent_frequency_rpm"] = {0, 3000, 9000};
  r["ambs"][0]["equivalent_damping_ns_m"] = {100, 80};
  EXPECT_EQ(field_of(r), "/rotor/ambs/0/equivalent_damping_ns_m");
}

TEST(RotorJsonTables, TablesRoundTripInTheirOwnUnit) {
  const auto a = rotor_from_json(tabulated_rotor());
  const json j = to_json(a);
  EXPECT_TRUE(j.at("bearings")[0].contains("frequency_rpm"));
  EXPECT_TRUE(j.at("bearings")[1].contains("frequency_rad_s"));
  EXPECT_EQ(j.at("bearings")[1].at("interpolation"), "pchip");
  const auto b = rotor_from_json(j);
  const auto ma = model::assemble(a), mb = model::assemble(b);
  for (double w : {0.0, 300.0, 900.0, 2000.0})
    EXPECT_LT((ma.K(model::Boundary::kSupported, w) - mb.K(model::Boundary::kSupported, w)).cwiseAbs().maxCoeff(),
              1e-9 * 3e6);  // rpm -> rad/s -> rpm rounds at 1e-16 relative
}

TEST(CampbellCommandTables, ModeFrequencyEvaluationReportsItsFixedPoint) {
  json req = {{"rotor", tabulated_rotor()}, {"speeds_rpm", {0, 5000, 10000}}, {"branches", 2}};
  const json speed = run_model_command("campbell", req);
  EXPECT_EQ(speed.at("coefficients").at("evaluated_at"), "rotor-speed");
  EXPECT_TRUE(speed.at("coefficients").at("frequency_dependent").get<bool>());
  EXPECT_FALSE(speed.at("campbell").at("branches")[0].contains("coefficient_iterations"));
  req["coefficients"] = {{"evaluated_at", "mode-frequency"}, {"tolerance", 1e-9}, {"max_iterations", 40}};
  const json mode = run_model_command("campbell", req);
  EXPECT_EQ(mode.at("coefficients").at("tolerance"), 1e-9);
  EXPECT_EQ(mode.at("coefficients").at("max_iterations"), 40);
  EXPECT_EQ(mode.at("coefficients").at("not_converged"), 0);
  const auto& it = mode.at("campbell").at("branches")[0].at("coefficient_iterations");
  EXPECT_GE(it[1].get<int>(), 2);
  // The first branch sits near 100 Hz, inside the table, where the left
  // bearing stiffens: read at the mode's frequency it differs from the rotor speed's.
  const double fs = speed.at("campbell").at("branches")[0].at("freq_hz")[1].get<double>();
  const double fm = mode.at("campbell").at("branches")[0].at("freq_hz")[1].get<double>();
  EXPECT_GT(std::abs(fs - fm), 1e-3 * fs);
  req["coefficients"]["max_iterations"] = 0;
  try {
    (void)run_model_command("campbell", req);
    FAIL() << "max_iterations 0 accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/coefficients/max_iterations");
  }
}

}  // namespace
}  // namespace amb::codec
