// Step-disturbance test (paper section 4, Figs. 10-11): a step force at the
// plant input -- at the actuator of one bearing axis, 20 N by default --
// with the rotor levitated at rest, recorded on that axis's sensor.
//
// Figures, all from the recorded sensor signal y(t) after the step:
//  - peak |y| and its time;
//  - settling time: the last time |y - y_end| exceeds 2 % of the peak
//    (y_end: mean of the last 10 % of the record; the PID's integral action
//    brings it back to zero);
//  - vibration energy near each given resonance: Parseval band energy
//    T/N * 2 sum |Y_k|^2 over the FFT bins within +-band of the frequency
//    [m^2 s] -- what the LQG's modal weighting is meant to remove (paper:
//    2nd and 3rd bending modes ring after the step with PID alone);
//  - static-stiffness loss: the quasi-static deflection plateau (mean y
//    over a window after the ringing, before the integrator takes over),
//    and the dynamic stiffness F / plateau. PID + LQG lowers it a little: the
//    LQG's DC gain works against the PID's proportional part (paper section
//    4: "the static stiffness is slightly decreased").
#pragma once

#include <vector>

#include "numerics/campaign/rig_session.hpp"

namespace amb::campaign {

struct StepTestConfig {
  double force_n = 20.0;
  int channel = 0;              ///< loop axis A x, A y, B x, B y
  double t_on_s = 0.05;
  double duration_s = 0.6;
  std::vector<double> resonance_hz;  ///< band energies at these
  double band_fraction = 0.1;
  double plateau_from_s = 0.015, plateau_to_s = 0.04;  ///< after the step
  int trace_points = 600;       ///< decimated trace (min/max keeps peaks)
};

void validate(const StepTestConfig& c);

struct StepTestResult {
  double peak_m = 0.0, peak_time_s = 0.0;
  double settling_time_s = 0.0;
  double plateau_m = 0.0, stiffness_n_m = 0.0;
  std::vector<double> band_energy_m2s;  ///< per resonance_hz
  std::vector<double> trace_t_s, trace_y_m;
};

/// The step is added to rig.backend's disturbances at the actuator node of
/// `channel`'s bearing. Throws RigFault when the rig trips (touchdown).
StepTestResult run_step_test(const SimRig& rig, const StepTestConfig& config);

}  // namespace amb::campaign
