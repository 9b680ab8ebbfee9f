// The design plant of an AMB rotor: the rotor model seen through the digital
// loop, and the PID that stabilises it (paper sections 2.3 and 3).
//
// What the controller "sees" is not the rotor alone: its current command goes
// through the DAC (zero-order hold), one sample of computation delay
// (configurable, fractional allowed) and the power amplifier (first order),
// and the displacement comes back through the sensor electronics (first
// order). The paper stresses that the measured FRF contains all of these and
// that designing on them lets the controller compensate (section 2.3). Two
// forms are built from the same pieces:
//  - continuous: delay and hold as one Pade approximant of e^{-s tau},
//    tau = (computation_delay_samples + 1/2) T (a ZOH is, to first order, half
//    a sample of delay) -- for LQG design and the closed-loop Campbell
//    diagram, which are continuous-time constructions;
//  - discrete: the amplifier-rotor-sensor chain discretised exactly with the
//    hold and the fractional input delay (design::c2d_zoh_delay) -- for every
//    stability check and the FRF the rig actually measures.
//
// Channel order follows the FEM model: per plane [AMB 1, AMB 2]; for both
// planes [1x, 2x, 1y, 2y]. The per-plane plant is the paper's Eq. 4 (no
// gyroscopics); the two-plane closed loop at speed includes them.
#pragma once

#include <vector>

#include "rt/core/types.hpp"
#include "numerics/design/pid.hpp"
#include "numerics/model/analysis.hpp"
#include "numerics/model/fem.hpp"
#include "numerics/model/reduction.hpp"

namespace amb::design::rotor {

struct DigitalLoop {
  double ts_s = 1e-4;                      ///< sample time (paper: 0.1 ms)
  double computation_delay_samples = 1.0;  ///< one sample of computation, fractional allowed
  double amplifier_bandwidth_hz = 1500.0;  ///< first-order current loop
  double sensor_bandwidth_hz = 5000.0;     ///< capacitive sensor electronics
  int pade_order = 3;                      ///< continuous form only
};

/// Throws ConfigError("/ts_s", ...) etc. for non-positive or inconsistent values.
void validate(const DigitalLoop& loop);

/// e^{-s tau} by the [n/n] Pade approximant, SISO, n in 1..8.
StateSpace pade_delay(double tau_s, int order);

/// First-order low-pass w/(s + w) on each of n channels.
StateSpace first_order_lag(double bandwidth_hz, Eigen::Index channels);

/// Continuous PID e -> u matching design::PidAxis: kp + ki/s + kd s/(1 + s/wf).
StateSpace pid_continuous(const PidAxis& pid);
StateSpace pid_continuous(const std::vector<PidAxis>& axes);

struct PlanePlant {
  model::PlaneModel rotor;      ///< Eq. 4: currents (+ forces) -> sensors (+ monitored planes)
  StateSpace continuous;        ///< current commands (n_amb) -> measured sensors (n_amb)
  DiscreteStateSpace discrete;  ///< same, exact ZOH + fractional delay
};

/// The x-plane design plant (the y plane is identical for isotropic supports).
PlanePlant plane_plant(const model::FemModel& model, const DigitalLoop& loop,
                       const model::PlaneModelOptions& options = {});

/// The PID-stabilised plant: the loop closed by the PID (u = -PID(y) + v),
/// from the added current v (where the LQG output enters) to the sensors.
struct StabilisedPlant {
  StateSpace continuous;
  DiscreteStateSpace discrete;
};
StabilisedPlant pid_stabilised(const PlanePlant& plant, const std::vector<PidAxis>& pid);

/// Which parts of the digital loop a continuous closed-loop analysis keeps.
/// Leaving one out makes it a unit gain: no amplifier lag = the current
/// follows its command, no sensor lag = the sensor reads the displacement,
/// no delay = the hold and the computation delay are gone. All three out
/// leave the rotor with its PID alone.
struct LoopElements {
  bool delay = true;
  bool amplifier_lag = true;
  bool sensor_lag = true;
};

/// The Campbell diagram of the rotor in closed loop with its PID at speed
/// (both planes, gyroscopics, amplifier, sensor, Pade delay, as `elements`
/// keeps them): the paper's Fig. 9. `pid` has one entry per AMB; the same
/// gains act in x and y. The rotor is projected on `basis_modes` undamped
/// modes per plane (<= 0: all of them). ConfigError("/n_branches") when
/// fewer closed-loop modes than n_branches are resonant at the first speed
/// (model::track_campbell).
model::CampbellResult closed_loop_campbell(const model::FemModel& model, const DigitalLoop& loop,
                                           const std::vector<PidAxis>& pid,
                                           const std::vector<double>& speeds_rpm, int n_branches,
                                           int basis_modes = 24, const LoopElements& elements = {});

/// The steady-state synchronous (1x) unbalance response of the rotor in
/// closed loop with its PID, at each speed: the full FEM model at the
/// AMB-levitated boundary (open-loop -kx, coupling, bearings, gyroscopics at
/// the speed) plus, per AMB and axis, the loop's frequency response at the
/// spin frequency W -- u = -H(iW) y with H = PID x amplifier lag x sensor lag x
/// e^{-iW tau}, tau = (computation_delay_samples + 1/2) ts (the hold as half a
/// sample, as the continuous form above). One complex n_dof solve per speed:
/// what a slow run-up's 1x tracker measures at that speed, without a
/// simulation. `pid` has one entry per AMB (x and y alike).
model::UnbalanceResponse closed_loop_unbalance_response(const model::FemModel& model, const DigitalLoop& loop,
                                                        const std::vector<PidAxis>& pid,
                                                        const std::vector<double>& speeds_rpm,
                                                        const std::vector<model::Unbalance>& unbalance,
                                                        const std::vector<int>& nodes);

/// The two-plane design plant at spin speed omega: current commands
/// [1x, 2x, 1y, 2y] (AMB order within each plane) -> measured sensors in the
/// same order, with the gyroscopic coupling of the planes, the amplifier and
/// sensor lags, and the hold plus the loop's fractional computation delay
/// discretised exactly (as plane_plant's discrete form). The rotor is
/// projected on `basis_modes` pseudo-modes (model::pseudo_modal_basis). This
/// is what a controller swap is checked against at speed: the per-plane plant
/// leaves out the gyroscopics that split forward and backward whirl.
DiscreteStateSpace plant_at_speed(const model::FemModel& model, const DigitalLoop& loop, double omega_rad_s,
                                  int basis_modes = 24);
/// The same at several speeds, sharing one pseudo-modal basis.
std::vector<DiscreteStateSpace> plants_at_speeds(const model::FemModel& model, const DigitalLoop& loop,
                                                 const std::vector<double>& omegas_rad_s, int basis_modes = 24);

/// Default decentralised PID for the paper rig (one entry per AMB), and the
/// loop it was tuned for. See docs/PAPER_RIG.md for how it was chosen.
std::vector<PidAxis> paper_rig_pid();
DigitalLoop paper_rig_loop();

}  // namespace amb::design::rotor
