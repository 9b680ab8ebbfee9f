// Model updating from measured natural frequencies (the paper's impulse test,
// section 2.2): adjust chosen parameters of the description so that the
// model's natural frequencies match the measured ones in the least-squares
// sense.
//
// Parameters are named by JSON pointers into the rotor description
// ("/sleeves/0/effective_diameter_m", "/disks/0/mass_kg", ...), the same
// paths the rotor file uses, so a lab script can say what to fit without
// knowing C++ (positions -- "/ambs/1/sensor_position_m", "/disks/0/position_m",
// "/sleeves/0/start_m" -- are named too; update_model itself fits only
// strictly positive magnitudes, numerics/calibration fits positions on a
// linear scale). They are fitted in log space (p = p0 e^s): positive by
// construction, and the Jacobian is scale free. The solver is Eigen's
// Levenberg-Marquardt (unsupported/Eigen/NonLinearOptimization, MINPACK's
// lmdif with a forward-difference Jacobian), bounds enforced by clamping.
//
// Residual of mode j: r_j = w_j (f_model,j / f_measured,j - 1). Measured mode
// j pairs with the j-th bending (non-rigid) mode of the chosen boundary; for
// free-free the rigid-body modes (2 per plane) are skipped.
#pragma once

#include <string>
#include <vector>

#include "numerics/model/fem.hpp"
#include "numerics/model/rotor.hpp"

namespace amb::model {

struct UpdateParameter {
  std::string path;  ///< JSON pointer into the description
  double lower = 0, upper = 0;  ///< bounds (0, 0 = initial/2 .. initial*2)
};

struct MeasuredFrequency {
  int mode = 1;           ///< 1 = first bending mode of the boundary
  double freq_hz = 0;
  double weight = 1.0;
};

struct ModeResidual {
  int mode = 0;
  double measured_hz = 0, initial_hz = 0, updated_hz = 0;
  double initial_error_pct = 0, updated_error_pct = 0;
};

struct UpdateResult {
  RotorDescription updated;
  std::vector<std::string> paths;
  std::vector<double> initial_values, values;
  /// 1-sigma standard errors from the Jacobian at the solution (empty when
  /// there are no more residuals than parameters).
  std::vector<double> std_errors;
  std::vector<ModeResidual> modes;
  int iterations = 0;
  double initial_cost = 0, final_cost = 0;  ///< 0.5 sum r^2
};

/// The number a JSON pointer names in a description; throws ConfigError
/// (field = `field`) for an unknown or absent path.
double& parameter_ref(RotorDescription& rotor, const std::string& path, const std::string& field = "");

/// Natural frequencies (Hz) of the bending modes of the x plane, rigid-body
/// modes skipped for FreeFree.
std::vector<double> bending_frequencies_hz(const FemModel& model, Boundary b, int count);

UpdateResult update_model(const RotorDescription& rotor, const std::vector<UpdateParameter>& parameters,
                          const std::vector<MeasuredFrequency>& measured,
                          Boundary b = Boundary::kFreeFree);

}  // namespace amb::model
