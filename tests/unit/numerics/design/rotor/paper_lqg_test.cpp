// The paper's parallel LQG on the paper rig (section 3, Table 2).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "rt/core/error.hpp"
#include "numerics/design/rotor/paper_lqg.hpp"
#include "numerics/model/presets.hpp"

namespace amb::design::rotor {
namespace {

struct Rig {
  model::FemModel model = model::assemble(model::paper_rig());
  DigitalLoop loop = paper_rig_loop();
  PlanePlant plant = plane_plant(model, loop);
};

// LQG1 and LQG2 with the Table 2 defaults: 20-state design plant, 6-state
// controller, stable with the exactly discretised delayed plant.
TEST(PaperLqg, Lqg1AndLqg2AreStableWithTheDelayedPlant) {
  const Rig rig;
  for (auto preset : {LqgPreset::kLqg1, LqgPreset::kLqg2}) {
    RotorLqgOptions o;
    o.preset = preset;
    const auto d = design_rotor_lqg(rig.plant, paper_rig_pid(), o, rig.loop);
    EXPECT_EQ(d.design_plant.n_states(), 20) << to_string(preset);
    EXPECT_EQ(d.lqg.controller_discrete.n_states(), 6) << to_string(preset);
    EXPECT_TRUE(d.check.stability.stable) << to_string(preset) << " max |z| " << d.check.stability.max_modulus;
    // Reduction: achieved error within the balanced-truncation bound.
    EXPECT_LE(d.lqg.hinf_error, d.lqg.error_bound * (1 + 1e-6)) << to_string(preset);
  }
}

// The first resonance the weights target is the first bending mode of the
// PID-stabilised rotor: the closed-loop Campbell diagram's lowest lightly
// damped branch at standstill. 2%: the Campbell uses the two-plane model with
// a 24-mode basis and the design plant is the 20-state reduction.
TEST(PaperLqg, FirstWeightedResonanceIsTheFirstBendingMode) {
  const Rig rig;
  const auto d = design_rotor_lqg(rig.plant, paper_rig_pid(), RotorLqgOptions{}, rig.loop);
  ASSERT_FALSE(d.resonance_hz.empty());
  const auto c = closed_loop_campbell(rig.model, rig.loop, paper_rig_pid(), {0.0, 10.0}, 6);
  double lowest = 1e9;
  for (const auto& b : c.branches)
    if (b.zeta[0] < 0.5 && b.freq_hz[0] > 1.0) lowest = std::min(lowest, b.freq_hz[0]);
  EXPECT_NEAR(d.resonance_hz[0] / lowest, 1.0, 0.02);
}

TEST(PaperLqg, BadOptionsNameTheField) {
  const Rig rig;
  RotorLqgOptions o;
  o.r = 0;
  try {
    design_rotor_lqg(rig.plant, paper_rig_pid(), o, rig.loop);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/r");
  }
  EXPECT_THROW(lqg_preset_from_string("LQG3", "/lqg/preset"), ConfigError);
}

// Issue 19's case: sensors 20 mm outboard of the actuators, PID kp 8,000 A/m,
// ki 1e5, kd 8 A s/m, 2 kHz roll-off. Table 2's LQG1 is then itself unstable
// (a right-half-plane pair at 107 +- 681i rad/s, measured 2026-12-17), which
// AB09BD refused ("A is not stable"). The reduction keeps the unstable part
// and reduces the stable one (AB09ND). Checked against the full-order
// controller, which the reduction did not produce: the reduced one has 6
// states, the full one's unstable poles exactly, and its DC gain (singular
// perturbation). 1e-8 relative for both: the full controller's A has norm
// 1.5e4 and condition 470, so the round-off floor is eps * 470 ~ 1e-13
// (measured: 2e-14 on the DC gain); the margin covers the conditioning of the
// stable/unstable separation.
TEST(PaperLqg, AnUnstableFullOrderLqgStillReducesToSixStates) {
  auto rotor = model::paper_rig();
  for (auto& a : rotor.ambs) a.sensor_position_m = a.actuator_position_m + (a.actuator_position_m < 0.3 ? -0.02 : 0.02);
  const auto m = model::assemble(rotor);
  const DigitalLoop loop = paper_rig_loop();
  auto pid = paper_rig_pid();
  for (auto& p : pid) {
    p.kp = 8000;
    p.ki = 1e5;
    p.kd = 8;
    p.derivative_cutoff_hz = 2000;
  }
  RotorLqgOptions o;
  o.preset = LqgPreset::kLqg1;
  const auto d = design_rotor_lqg(plane_plant(m, loop), pid, o, loop);
  const auto& full = d.lqg.controller_full;
  const auto& red = d.lqg.controller_reduced;
  const CVec pf = Eigen::EigenSolver<Mat>(full.A).eigenvalues();
  std::vector<cdouble> unstable;
  for (Eigen::Index i = 0; i < pf.size(); ++i)
    if (pf(i).real() >= 0) unstable.push_back(pf(i));
  ASSERT_FALSE(unstable.empty()) << "the case no longer has an unstable LQG: pick another";
  EXPECT_EQ(d.lqg.controller_unstable_poles, static_cast<Eigen::Index>(unstable.size()));
  ASSERT_EQ(red.n_states(), 6);
  const CVec pr = Eigen::EigenSolver<Mat>(red.A).eigenvalues();
  for (const cdouble p : unstable) {
    double best = 1e300;
    for (Eigen::Index i = 0; i < pr.size(); ++i) best = std::min(best, std::abs(pr(i) - p));
    EXPECT_LT(best, 1e-8 * std::abs(p)) << p;
  }
  const Mat k0 = full.D - full.C * full.A.partialPivLu().solve(full.B);
  const Mat kr0 = red.D - red.C * red.A.partialPivLu().solve(red.B);
  EXPECT_LE((k0 - kr0).norm(), 1e-8 * k0.norm());
  EXPECT_LE(d.lqg.hinf_error, d.lqg.error_bound * (1 + 1e-6));
}

}  // namespace
}  // namespace amb::design::rotor
