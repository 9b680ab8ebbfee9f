// The paper's parallel LQG for the AMB rotor (section 3, Table 2), on top of
// the generic design::design_lqg.
//
// Steps: the PID-stabilised plane plant (continuous, with amplifier, sensor
// and Pade delay: ~30 states) is first brought to the paper's 20 states by
// DC-preserving balanced reduction (its extra states are delay, filter and
// integrator dynamics far from the rotor modes), then the LQG is designed on
// it with modal weighting and reduced 20 -> 6 (singular perturbation) and
// discretised; the controller that runs is PID + LQG in parallel.
//
// Table 2 weights are per *resonance*, not per modal block: the modal form
// of the stabilised plant also has real-pole blocks and blocks of the
// amplifier, sensor and delay. Resonances are the complex blocks with damping
// ratio below 0.5 and frequency below a quarter of the sample rate, in
// frequency order; resonance 1 is the first bending mode, 2 and 3 the two
// bearing modes (paper Fig. 9). Presets:
//   LQG1: q = [150 150; 150 150] on resonance 1, 0.2-blocks elsewhere
//         ("1st mode only", paper Figs. 14);
//   LQG2: LQG1 + [50 50; 50 50] on resonances 2 and 3 ("1st and 2nd mode",
//         Fig. 15; the 2nd and 3rd resonances are almost identical);
// R = 0.1 I, Qe = 150 I, Re = 0.05 I, Gn = 0.7 I (Table 2). The numbers
// depend on units and on the modal normalisation. Convention: the LQG is
// designed with the sensor outputs in units of 10 um (0.01 mm) and the
// currents in amperes, so Re = 0.05 is a sensor noise of 2.2 um rms, and the
// modal blocks balanced as in numerics/design/modal.hpp (||B_i|| = ||C_i||); the
// designed controller is then rescaled to take metres like every other
// controller. This keeps the paper's stated intent -- the 1st mode weighted
// three times the 2nd and 3rd, all others barely. Why 10 um: with um units
// (10x larger gains) the full-order LQG1 controller is itself unstable and
// cannot be reduced by balanced methods, with 5 um units LQG1's reduced loop
// is zone D; at 10 um both presets reduce to 6 states and stay in zones A-C
// on the paper rig (docs/PAPER_RIG.md).
#pragma once

#include <string>
#include <vector>

#include "numerics/design/checks.hpp"
#include "numerics/design/lqg.hpp"
#include "numerics/design/rotor/rotor_plant.hpp"

namespace amb::design::rotor {

enum class LqgPreset { kLqg1, kLqg2 };
LqgPreset lqg_preset_from_string(const std::string& s, const std::string& field);
const char* to_string(LqgPreset p);

struct RotorLqgOptions {
  LqgPreset preset = LqgPreset::kLqg1;
  double q_first = 150.0, q_second = 50.0, q_rest = 0.2;  ///< Table 2
  double r = 0.1, qe_scale = 150.0, re = 0.05, gn_scale = 0.7;
  Eigen::Index plant_order = 20;   ///< states of the design plant (0: keep all)
  Eigen::Index reduced_order = 6;  ///< controller states after reduction (0: keep all)
  double output_scale = 1e5;       ///< design units per metre of the sensor outputs (10 um)
};

struct RotorLqgDesign {
  StateSpace design_plant;               ///< stabilised plant, reduced to plant_order
  std::vector<Eigen::Index> resonance_blocks;  ///< modal block index of each resonance
  std::vector<double> resonance_hz;
  LqgResult lqg;
  DiscreteStateSpace pid_plus_lqg;       ///< y -> v (u = -v), the controller that runs
  LoopCheck check;                       ///< on the exact discrete plant with delay
};

RotorLqgDesign design_rotor_lqg(const PlanePlant& plant, const std::vector<PidAxis>& pid,
                                const RotorLqgOptions& options, const DigitalLoop& loop);

}  // namespace amb::design::rotor
