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

TEST(RunupJob, EachUnbalanceActsAtItsPosition) {
  const auto rotor = model::paper_rig();
  const auto m = model::assemble(rotor);
  const double off = rotor.ambs[0].actuator_position_m + 1e-4;
  const json list = {{{"position_m", rotor.disks[0].position_m}, {"mass_eccentricity_kg_m", 1e-5}},
                     {{"position_m", off}, {"mass_eccentricity_kg_m", 2e-6}, {"phase_deg", 90}}};
  const auto job = runup_job_from_json(with_unbalance(held_at(2000), list));
  const auto& u = job.rig->backend.plant.unbalance;
  ASSERT_EQ(u.size(), 2u);
  // The disk sits on a node of its own; 0.1 mm off a mesh node the rig's mesh
  // is split there (one node more before the disk), not snapped to that node.
  ASSERT_EQ(job.rig->backend.extra_nodes_m, std::vector<double>{off});
  const auto split = model::assemble(rotor, {off});
  EXPECT_EQ(u[0].node, split.disk_nodes[0]);
  EXPECT_EQ(u[0].node, m.disk_nodes[0] + 1);
  EXPECT_NEAR(split.node_z_m[static_cast<size_t>(u[1].node)], off, 1e-12);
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

// The must-show of issue 15 for the simulated rig: an unbalance at 0.313 m,
// between the 10 mm mesh's nodes 0.31 and 0.32, equals the same rotor meshed
// with a node there (a point mass of 1e-300 kg, which adds the node and
// nothing measurable to M), to 1e-6 of the largest phasor at the three
// planes. Both rigs step the same matrices, so the difference is round-off;
// snapped to 0.31 m (the old behaviour) it differs by more than 1e-4.
TEST(RunupJob, AnOffNodeUnbalanceEqualsTheRotorMeshedWithANodeThere) {
  const json unbalance = json::array({{{"position_m", 0.313}, {"mass_eccentricity_kg_m", 1e-5}}});
  const auto split = last_phasors(with_unbalance(held_at(2000), unbalance));
  auto rotor = model::paper_rig();
  rotor.point_masses.push_back({"node at 0.313", 0.313, 1e-300});
  json meshed = with_unbalance(held_at(2000), unbalance);
  meshed.erase("preset");
  meshed["rotor"] = to_json(rotor);
  const auto own = last_phasors(meshed);
  json snapped_list = unbalance;
  snapped_list[0]["position_m"] = 0.31;
  const auto snapped = last_phasors(with_unbalance(held_at(2000), snapped_list));
  double scale = 0, diff = 0, snap = 0;
  for (size_t k = 0; k < own.size(); ++k) {
    scale = std::max(scale, std::abs(own[k]));
    diff = std::max(diff, std::abs(split[k] - own[k]));
    snap = std::max(snap, std::abs(snapped[k] - own[k]));
  }
  ASSERT_GT(scale, 1e-7);
  EXPECT_LT(diff, 1e-6 * scale);
  EXPECT_GT(snap, 1e-4 * scale);
}

}  // namespace
}  // namespace amb::codec
