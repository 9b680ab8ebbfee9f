// The paper's parallel LQG on the paper rig (section 3, Table 2).
#include <gtest/gtest.h>

#include <cmath>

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

}  // namespace
}  // namespace amb::design::rotor
