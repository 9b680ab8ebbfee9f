// Calibration to operating data (issue 19): fit any set of parameters of the
// rotor description to any mix of measurements, by weighted least squares,
// with confidence intervals and a statement of what the data cannot
// determine.
//
// Parameters are JSON pointers into the description (model::parameter_ref:
// "/ambs/1/sensor_position_m", "/sleeves/0/effective_diameter_m", ...) with
// bounds. Parametrisation (the rule): a position (a path ending in
// "position_m" or "start_m") or a parameter whose lower bound is <= 0 is
// fitted on a linear scale, x = (p - p0) / (upper - lower); any other
// parameter is a strictly positive magnitude and is fitted in log space,
// x = ln(p / p0) / ln(upper / lower). Either way the bounds span 1 in x, so
// the Jacobian's columns are comparable (the identifiability threshold is
// relative to them). `scale` overrides the rule (log needs lower > 0).
// Default bounds when none are given: initial / 2 .. 2 x initial for a log
// parameter; a linear one needs explicit bounds.
//
// Measurements (each predicts one number, an FRF entry a complex one):
//  - natural frequency: the mode-th bending mode of `boundary` (free-free:
//    rigid-body modes skipped), model::bending_frequencies_hz -- the impulse
//    test of model::update_model;
//  - critical speed: the index-th forward (or backward) critical speed, in
//    speed order, of the closed-loop Campbell diagram under the PID
//    (design::rotor::closed_loop_campbell: gyroscopics, amplifier, sensor,
//    Pade delay; overdamped branches are not critical speeds) on 0 ..
//    campbell_max_rpm;
//  - FRF entry: G(output, input) of the design plant at a frequency and speed
//    (design::rotor::plant_at_speed: hold, fractional delay, lags, exact
//    discretisation -- what G = Y U^+ measures in the PID loop), or of the
//    PID-stabilised plant (added current -> sensors, the loop closed), in the
//    loop channel order [A x, A y, B x, B y];
//  - amplitude ratio of a run-up peak: major semi-axis of the 1x orbit at one
//    monitor plane over that at another, at the measured peak speed, from the
//    closed-loop steady-state unbalance response
//    (design::rotor::closed_loop_unbalance_response; unbalance at the given
//    position, default the first disk; the ratio does not depend on its size).
//
// Residuals are relative errors times a weight: r = w (model / measured - 1)
// (an FRF entry: ln(model / measured), real and imaginary part, i.e. the
// log-magnitude and phase errors, two residuals). With a standard deviation
// sigma in the measurement's units (Hz, rpm, |G|, ratio) the weight is
// |measured| / sigma, so r = (model - measured) / sigma to first order.
// A prediction the model cannot make at some parameter values (no k-th
// critical speed below campbell_max_rpm, a mode beyond those computed)
// counts as 0 (r = -w), and at the initial values is a ConfigError.
#pragma once

#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "numerics/design/pid.hpp"
#include "numerics/design/rotor/rotor_plant.hpp"
#include "numerics/model/analysis.hpp"
#include "numerics/model/rotor.hpp"

namespace amb::calibration {

enum class Scale { kAuto, kLog, kLinear };

struct Parameter {
  std::string path;                    ///< JSON pointer into the description
  std::optional<double> lower, upper;  ///< bounds (both or neither)
  Scale scale = Scale::kAuto;
};

struct NaturalFrequency {
  int mode = 1;  ///< 1 = first bending mode of the boundary
  double freq_hz = 0;
};
struct CriticalSpeed {
  int index = 1;  ///< 1 = the lowest of that whirl
  model::Whirl whirl = model::Whirl::kForward;
  double speed_rpm = 0;
};
enum class FrfTransfer { kPlant, kPidStabilised };
struct FrfEntry {
  double freq_hz = 0;
  int output = 0, input = 0;  ///< loop channels [A x, A y, B x, B y]
  cdouble value;
  FrfTransfer transfer = FrfTransfer::kPlant;
  double speed_rpm = 0;
};
struct AmplitudeRatio {
  double speed_rpm = 0;
  int plane = 0, reference_plane = 0;  ///< monitor planes, description order
  double ratio = 0;                    ///< major(plane) / major(reference_plane)
  std::optional<double> unbalance_position_m;  ///< default: the first disk
};

struct Measurement {
  std::variant<NaturalFrequency, CriticalSpeed, FrfEntry, AmplitudeRatio> what;
  double weight = 1.0;           ///< on the relative error
  std::optional<double> sigma;   ///< standard deviation, measurement units; sets the weight
  std::string field;             ///< JSON pointer of the measurement (errors, reports)
};

struct Options {
  model::Boundary boundary = model::Boundary::kFreeFree;  ///< of the natural frequencies
  design::rotor::DigitalLoop loop = design::rotor::paper_rig_loop();
  std::vector<design::PidAxis> pid = design::rotor::paper_rig_pid();  ///< one per AMB
  double campbell_max_rpm = 0;    ///< 0: 1.25 x the highest measured critical speed
  double campbell_step_rpm = 200; ///< grid of the Campbell sweep (criticals interpolated)
  int campbell_branches = 8;
  int basis_modes = 24;
  double undetermined_threshold = 1e-6;  ///< relative singular value
  int max_evaluations = 200;
};

struct ParameterEstimate {
  std::string path;
  double initial = 0, value = 0, lower = 0, upper = 0;
  bool log_scale = false;
  bool at_bound = false;
  bool determined = true;        ///< false: in an undetermined direction or CI wider than the bounds
  std::string note;              ///< why not determined
  std::optional<double> std_error;          ///< 1 sigma, linearised, physical units
  /// 1 sigma from the stated sigmas alone (s^2 = 1), when every measurement
  /// has one and std_error is scaled by the residual variance instead.
  std::optional<double> std_error_stated;
  std::optional<double> ci95_low, ci95_high;  ///< in physical units (asymmetric for log)
};

struct UndeterminedCombination {
  double singular_value = 0;        ///< relative to the largest
  std::vector<double> components;   ///< per parameter, in the scaled coordinates (unit vector)
};

struct PredictionRow {
  std::string kind, field;
  double measured = 0, initial = 0, fitted = 0;  ///< FRF: magnitudes
  double measured_phase_deg = 0, initial_phase_deg = 0, fitted_phase_deg = 0;  ///< FRF only
  double weight = 1;
  bool available = true;  ///< the model could predict it at the solution
};

struct Result {
  model::RotorDescription updated;
  std::vector<ParameterEstimate> parameters;
  std::vector<PredictionRow> predictions;
  Mat correlation;  ///< n x n, NaN for undetermined parameters or without a variance
  Vec singular_values;
  std::vector<UndeterminedCombination> undetermined;
  int residuals = 0, dof = 0, iterations = 0, evaluations = 0;
  double variance_factor = 1, quantile95 = 1.96, threshold = 1e-6;
  std::string variance_source, solver_status;
  double initial_cost = 0, final_cost = 0;  ///< 0.5 sum r^2
};

/// Throws ConfigError (JSON pointer: "/parameters/k/...", or the
/// measurement's field) for bad input, NumericError when a model fails.
Result calibrate(const model::RotorDescription& rotor, const std::vector<Parameter>& parameters,
                 const std::vector<Measurement>& measurements, const Options& options = {});

}  // namespace amb::calibration
