// The run-up request's unbalance list: where each unbalance goes, how it is
// refused, and that the tracked 1x response is the linear superposition of
// the parts (the linear plant's response is linear in the unbalance forces).
#include "app/codec/runup_job.hpp"

#include <gtest/gtest.h>

#include <complex>

#include "app/codec/model_json.hpp"
#include "numerics/model/fem.hpp"
#include "numerics/model/presets.hpp"
#include "rt/core/error.hpp"
#include "rt/core/units.hpp"

namespace amb::codec {
namespace {

using nlohmann::json;

json held_at(double rpm) {
  return {{"preset", "paper-rig"}, {"max_rpm", rpm}, {"speed_steps_rpm", {rpm}}, {"step_dwell_s", 2.0},
          {"accel_rpm_s", 2000}, {"low_speed_rpm", 900}, {"op_min_rpm", 0}, {"op_max_rpm", rpm},
          {"rig", {{"noise_rms_m", 0.0}}}};  // noiseless, so that parts add exactly
}

json with_unbalance(json req, const json& list) {
  req["unbalance"] = list;
  return req;
}

// The 1x phasors of the last (steady) row at the three planes.
std::array<std::complex<double>, 6> last_phasors(const json& req) {
  const RunupJob job = runup_job_from_json(req);
  const auto r = campaign::run_runup(*job.rig, job.plan);
  const auto& row = r.rows.back();
  std::array<std::complex<double>, 6> out{};
  for (size_t p = 0; p < 3; ++p) {
    out[2 * p] = row.planes[p].x_m;
    out[2 * p + 1] = row.planes[p].y_m;
  }
  return out;
}

TEST(RunupJob, EachUnbalanceGoesToTheNodeNearestItsPosition) {
  const auto rotor = model::paper_rig();
  const auto m = model::assemble(rotor);
  const json list = {{{"position_m", rotor.disks[0].position_m}, {"mass_eccentricity_kg_m", 1e-5}},
                     {{"position_m", rotor.ambs[0].actuator_position_m + 1e-4}, {"mass_eccentricity_kg_m", 2e-6},
                      {"phase_deg", 90}}};
  const auto job = runup_job_from_json(with_unbalance(held_at(2000), list));
  const auto& u = job.rig->backend.plant.unbalance;
  ASSERT_EQ(u.size(), 2u);
  EXPECT_EQ(u[0].node, m.disk_nodes[0]);
  EXPECT_EQ(u[1].node, m.amb_actuator_nodes[0]);  // 0.1 mm off a mesh node: that node
  EXPECT_DOUBLE_EQ(u[1].mass_eccentricity_kg_m, 2e-6);
  EXPECT_NEAR(u[1].phase_rad, kPi / 2, 1e-15);
  // Without a list: unbalance_kg_m (default 1e-5) at the disk, as before.
  const auto plain = runup_job_from_json(held_at(2000));
  ASSERT_EQ(plain.rig->backend.plant.unbalance.size(), 1u);
  EXPECT_EQ(plain.rig->backend.plant.unbalance[0].node, m.disk_nodes[0]);
  EXPECT_DOUBLE_EQ(plain.rig->backend.plant.unbalance[0].mass_eccentricity_kg_m, 1e-5);
}

TEST(RunupJob, RefusesAnUnbalanceOffTheShaftOrGivenTwice) {
  const auto expect_field = [](const json& req, const std::string& field) {
    try {
      runup_job_from_json(req);
      FAIL() << "accepted " << req.dump();
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), field);
    }
  };
  expect_field(with_unbalance(held_at(2000), {{{"position_m", 0.7}, {"mass_eccentricity_kg_m", 1e-5}}}),
               "/unbalance/0/position_m");
  json both = with_unbalance(held_at(2000), {{{"position_m", 0.3}, {"mass_eccentricity_kg_m", 1e-5}}});
  both["unbalance_kg_m"] = 1e-5;
  expect_field(both, "/unbalance_kg_m");
  json live = held_at(2000);
  live["live"] = true;
  live["unbalance"] = json::array({{{"position_m", 0.3}, {"mass_eccentricity_kg_m", 1e-5}}});
  expect_field(live, "/unbalance");
}

// Disk + AMB 1 sleeve together = the two runs apart, phasor by phasor, at a
// held 2,000 rpm. The tracker fits whole revolutions of a steady response, so
// the residue is the unsettled transient and round-off: 1e-4 of the largest
// phasor (the test fails at 1e-2 if one part is dropped or misplaced).
TEST(RunupJob, TheResponseToSeveralUnbalancesIsTheSumOfTheParts) {
  const auto rotor = model::paper_rig();
  const json disk = {{"position_m", rotor.disks[0].position_m}, {"mass_eccentricity_kg_m", 1e-5}};
  const json sleeve = {{"position_m", rotor.ambs[0].actuator_position_m}, {"mass_eccentricity_kg_m", 4e-6},
                       {"phase_deg", 120}};
  const auto a = last_phasors(with_unbalance(held_at(2000), json::array({disk})));
  const auto b = last_phasors(with_unbalance(held_at(2000), json::array({sleeve})));
  const auto ab = last_phasors(with_unbalance(held_at(2000), json::array({disk, sleeve})));
  double scale = 0;
  for (const auto& z : ab) scale = std::max(scale, std::abs(z));
  ASSERT_GT(scale, 1e-7);
  for (size_t k = 0; k < ab.size(); ++k) EXPECT_LT(std::abs(ab[k] - a[k] - b[k]), 1e-4 * scale) << k;
  // Each part matters at some plane: the sleeve's share is not negligible.
  double sleeve_share = 0;
  for (const auto& z : b) sleeve_share = std::max(sleeve_share, std::abs(z) / scale);
  EXPECT_GT(sleeve_share, 0.05);
}

}  // namespace
}  // namespace amb::codec
