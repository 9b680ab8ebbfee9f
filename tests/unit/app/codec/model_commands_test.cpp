// The model commands as the CLI and the daemon run them (app/codec/model_commands.hpp)
// and campbell-cl (app/codec/design_commands.hpp): honest branch output.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "app/codec/design_commands.hpp"
#include "app/codec/model_commands.hpp"
#include "app/codec/model_json.hpp"
#include "numerics/model/analysis.hpp"
#include "numerics/model/fem.hpp"
#include "numerics/model/presets.hpp"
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

// Unbalance off the nodes (issue 15 must-show): `amb unbalance` with 1e-5 kg m
// at 0.31 m on the paper rig meshed at 25 mm (no node there) equals the
// numerics' response of the same rotor meshed with a node at 0.31 m (a
// monitor plane there; the unbalance on that node), at the three planes,
// 0..10,000 rpm on bearings, to 1e-6 of each plane's peak. The command splits
// the mesh at the unbalance, so the two models are the same mesh and agree to
// rounding (measured ~1e-15); the output says so (applied on a node of its
// own, mesh_split). Snapped to the nearest node, as before, they would differ
// by more than 1e-3 (analysis_test).
TEST(UnbalanceCommand, OffNodeUnbalanceEqualsAMeshWithANodeThere) {
  model::RotorDescription rig = model::paper_rig();
  rig.sections[0].elements = 24;
  ASSERT_EQ(model::assemble(rig).load_point(0.31).node, -1);
  const json out = run_model_command(
      "unbalance", {{"rotor", to_json(rig)},
                    {"boundary", "supported"},
                    {"unbalance", {{{"position_m", 0.31}, {"mass_eccentricity_kg_m", 1e-5}, {"phase_deg", 20.0}}}},
                    {"speed_range", {{"from_rpm", 0}, {"to_rpm", 10000}, {"count", 101}}}});
  const json& applied = out.at("unbalance_applied").at(0);
  EXPECT_EQ(applied.at("applied"), "node");
  EXPECT_TRUE(applied.at("mesh_split").get<bool>());
  EXPECT_NEAR(applied.at("node_z_m").get<double>(), 0.31, 1e-12);

  model::RotorDescription ref = rig;
  ref.monitor_planes.push_back({"at-unbalance", 0.31});
  const model::FemModel m = model::assemble(ref);
  std::vector<double> rpm;
  for (int k = 0; k <= 100; ++k) rpm.push_back(100.0 * k);
  const std::vector<int> planes(m.monitor_nodes.begin(), m.monitor_nodes.begin() + 3);
  const auto r = model::unbalance_response(m, model::Boundary::kSupported, rpm,
                                           {{m.node_at(0.31), 1e-5, 20.0 * kPi / 180.0}}, planes);
  const auto& jp = out.at("response").at("planes");
  ASSERT_EQ(jp.size(), 3u);
  for (size_t k = 0; k < 3; ++k) {
    const auto major = jp[k].at("orbit_major_m").get<std::vector<double>>();
    const auto ax = jp[k].at("amplitude_x_m").get<std::vector<double>>();
    double peak = 0, err = 0;
    for (size_t s = 0; s < rpm.size(); ++s) peak = std::max(peak, r.response[s][k].major_m);
    for (size_t s = 0; s < rpm.size(); ++s) {
      err = std::max(err, std::abs(major[s] - r.response[s][k].major_m));
      err = std::max(err, std::abs(ax[s] - std::abs(r.response[s][k].x)));
    }
    EXPECT_LT(err / peak, 1e-6) << jp[k].at("name");
  }
  // Off the shaft: named.
  EXPECT_EQ(field_of([&] {
              run_model_command("unbalance", {{"preset", "paper-rig"},
                                              {"unbalance", {{{"position_m", 0.7}, {"mass_eccentricity_kg_m", 1e-5}}}}});
            }),
            "/unbalance/0/position_m");
}

// `amb static` on the paper rig levitated: per AMB the force, the static
// current and kx, ki at the operating point; the currents carry the weight
// (sum of ki i over the AMBs plus the coupling spring equals the rotor's
// weight, to 1e-9: the same balance as statics_test, through the JSON), and
// a point load is reported where it acted (between nodes: shape functions).
TEST(StaticCommand, LevitatedPaperRigReportsTheOperatingPoint) {
  const json out = run_model_command(
      "static", {{"preset", "paper-rig"}, {"boundary", "amb-levitated"},
                 {"loads", {{{"position_m", 0.31}, {"force_n", {0.0, -1.0}}}}}});
  ASSERT_EQ(out.at("ambs").size(), 2u);
  double carried = 0;
  for (const auto& a : out.at("ambs")) {
    EXPECT_EQ(a.at("law"), "magnet");
    EXPECT_TRUE(a.at("within_bias").get<bool>());
    const auto& y = a.at("y");
    EXPECT_GT(y.at("current_a").get<double>(), 0.0);  // lifting: y up
    carried += y.at("force_n").get<double>();
  }
  const auto& d = out.at("deflection");
  const auto z = d.at("z_m").get<std::vector<double>>();
  const auto yq = d.at("y_m").get<std::vector<double>>();
  ASSERT_EQ(z.front(), 0.0);  // the coupling node
  const double coupling = -2.0e4 * yq.front();
  const double weight = -out.at("weight_n")[1].get<double>() + 1.0;
  EXPECT_LT(std::abs(carried + coupling - weight) / weight, 1e-9);
  EXPECT_EQ(out.at("loads_applied")[0].at("applied"), "shape-functions");
  EXPECT_EQ(field_of([&] { run_model_command("static", {{"preset", "paper-rig"}, {"boundary", "free-free"}}); }),
            "/boundary");
}

// Negative equivalent stiffness passes the rotor schema (it had minimum 0):
// the supported paper rig with -1e5 N/m per AMB has unstable rigid modes,
// reported as negative frequencies.
TEST(RotorJson, NegativeEquivalentStiffnessPassesTheSchema) {
  json rotor = to_json(model::paper_rig());
  for (auto& a : rotor.at("ambs")) a["equivalent_stiffness_n_m"] = -1e5;
  const json out = run_model_command("modes", {{"rotor", rotor}, {"boundary", "supported"}, {"count", 2}});
  EXPECT_LT(out.at("undamped_planar_hz")[0].get<double>(), 0.0);
}

// modes with torsional_axial: the torsional and axial frequencies, apart from
// the lateral ones, and the coupling's torsional spring in the rotor JSON
// reaches them (a stiffer drive raises the first torsional mode).
TEST(ModesCommand, TorsionalAndAxialFrequenciesAreReportedApart) {
  json rotor = to_json(model::paper_rig());
  const json free = run_model_command("modes", {{"rotor", rotor}, {"torsional_axial", true}, {"count", 3}});
  ASSERT_EQ(free.at("torsional_hz").size(), 3u);
  ASSERT_EQ(free.at("axial_hz").size(), 3u);
  EXPECT_TRUE(free.contains("undamped_planar_hz"));
  rotor["coupling"]["k_torsional_nm_rad"] = 50.0;
  const json held = run_model_command("modes", {{"rotor", rotor}, {"torsional_axial", true}, {"count", 3}});
  EXPECT_GT(held.at("torsional_hz")[0].get<double>(), free.at("torsional_hz")[0].get<double>() + 1.0);
}

// reduce's force inputs at their true position (issue 15): 0.313 m on the
// paper rig's 10 mm mesh gets a node of its own and says so; its input column
// equals the rotor meshed with a node there (a 1e-300 kg point mass) to
// round-off (1e-12 of the column), where the nearest node (0.31 m) did not.
TEST(ReduceCommand, ForceInputsActAtTheirPosition) {
  json req = {{"preset", "paper-rig"}, {"n_modes", 10}, {"force_positions_m", {0.313}}};
  const json a = run_model_command("reduce", req);
  const auto& applied = a.at("forces_applied")[0];
  EXPECT_NEAR(applied.at("node_z_m").get<double>(), 0.313, 1e-12);
  EXPECT_TRUE(applied.at("mesh_split").get<bool>());
  auto rotor = model::paper_rig();
  rotor.point_masses.push_back({"node", 0.313, 1e-300});
  json req_b = {{"rotor", to_json(rotor)}, {"n_modes", 10}, {"force_positions_m", {0.313}}};
  const json b = run_model_command("reduce", req_b);
  EXPECT_FALSE(b.at("forces_applied")[0].at("mesh_split").get<bool>());
  const Mat Ba = matrix_from_json(a.at("state_space").at("B"), "/B"), Bb = matrix_from_json(b.at("state_space").at("B"), "/B");
  ASSERT_EQ(Ba.cols(), Bb.cols());
  // Mode shapes are defined up to sign: compare |B|.
  const Eigen::Index f = Ba.cols() - 1;
  EXPECT_LT((Ba.col(f).cwiseAbs() - Bb.col(f).cwiseAbs()).norm(), 1e-12 * Bb.col(f).norm());
  req["force_positions_m"] = {0.31};
  const json snapped = run_model_command("reduce", req);
  const Mat Bs = matrix_from_json(snapped.at("state_space").at("B"), "/B");
  EXPECT_GT((Bs.col(f).cwiseAbs() - Bb.col(f).cwiseAbs()).norm(), 1e-3 * Bb.col(f).norm());
  req["force_positions_m"] = {0.7};
  EXPECT_EQ(field_of([&] { (void)run_model_command("reduce", req); }), "/force_positions_m/0");
}

}  // namespace
}  // namespace amb::codec
