// Model validation of the rig (paper section 2.3, Figs. 6-7): the physical
// parameters a lab corrects after an FRF campaign -- kx and ki of each AMB,
// the loop's transport delay, optionally the amplifier bandwidth -- fitted so
// that the model's FRF matches the measured one (numerics/ident/validation.hpp).
//
// The model FRF is the exact discrete FRF of the rig model with those
// parameters (SimBackend::current_to_sensor_frf: FEM rotor, modal truncation
// with static residual, ZOH, amplifier and sensor lags, whole + fractional
// delay), i.e. what the estimator measures on a noise-free rig, so a
// converged fit leaves only the noise and whatever the model family lacks.
//
// Compared entries: the in-plane ones at standstill (x inputs -> x outputs,
// y -> y: 8 of the 16); the cross-plane entries are zero in the model at
// zero speed and pure noise in the measurement.
#pragma once

#include <string>
#include <vector>

#include "numerics/ident/validation.hpp"
#include "rt/io/sim_backend.hpp"

namespace amb::campaign {

struct RigModelParameters {
  std::vector<double> kx_n_m, ki_n_a;   ///< per AMB, in the rotor's order
  double delay_s = 0.0;                 ///< transport delay of the current command
  double amplifier_bandwidth_hz = 0.0;  ///< 0 = ideal
};

/// The parameters a rig model config carries (AMB gains of its rotor times
/// the chain's kx/ki scales, the chain's delay and amplifier bandwidth).
RigModelParameters rig_parameters(const io::SimBackendConfig& config);
/// `config` with its rotor's AMB gains, delay and amplifier bandwidth
/// replaced (chain scales reset to 1). Throws ConfigError on size mismatch.
io::SimBackendConfig with_parameters(const io::SimBackendConfig& config, const RigModelParameters& p);

/// Exact discrete FRF (4 x 4 per frequency, loop channel order) of the rig
/// model at standstill.
std::vector<CMat> rig_model_frf(const io::SimBackendConfig& config, const std::vector<double>& frequencies_hz);

struct RigValidationOptions {
  bool fit_kx = true, fit_ki = true, fit_delay = true, fit_amplifier_bandwidth = false;
  double min_coherence = 0.5;
  int max_evaluations = 400;
};

struct RigValidationResult {
  ident::FitResult fit;
  RigModelParameters nominal, fitted;
  io::SimBackendConfig validated;  ///< the nominal config with the fitted parameters
  ident::Pairs pairs;
};

/// In-plane output/input pairs of the loop channel order [A x, A y, B x, B y].
ident::Pairs in_plane_pairs();

RigValidationResult validate_rig_model(const io::SimBackendConfig& nominal, const ident::FrfData& measured,
                                       const RigValidationOptions& options = {});

}  // namespace amb::campaign
