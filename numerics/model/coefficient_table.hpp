// Support coefficients tabulated against frequency: fluid-film bearings,
// seals and controlled AMBs are described this way (a bearing code's output,
// or an AMB's controller seen as a spring and damper at each frequency).
//
// A table is one ascending list of frequencies [rad/s] and, per coefficient,
// one value at each. Between the points a coefficient is interpolated
// monotonically: linearly (the default), or by PCHIP, the shape-preserving
// piecewise cubic Hermite interpolant of Fritsch and Carlson (SIAM J. Numer.
// Anal. 17, 1980), with the slopes of Fritsch and Butland's weighted harmonic
// mean inside and the three-point end rule of Moler's pchip (Numerical
// Computing with MATLAB, 2004, sec. 3.4; scipy's PchipInterpolator uses the
// same). Both stay inside the range of the neighbouring points, so a table of
// positive damping never gives a negative one in between. Beyond the table
// the end values are held: no extrapolation, which could invent a negative
// stiffness the table does not contain.
//
// Which frequency the table is read at is the analysis's choice
// (numerics/model/analysis.hpp, CoefficientEvaluation): the rotor speed, as
// ROSS does along a Campbell sweep, or each mode's own damped frequency.
#pragma once

#include <string>
#include <vector>

namespace amb::model {

enum class Interpolation { kLinear, kPchip };

struct CoefficientTable {
  std::vector<double> frequency_rad_s;        ///< >= 0, strictly ascending, at least 2
  std::vector<std::vector<double>> columns;   ///< one per coefficient, each one value per frequency
  Interpolation interpolation = Interpolation::kLinear;
  /// How the description gave the frequencies (rpm or rad/s): only for
  /// naming fields in errors and writing the description back the same way.
  bool given_in_rpm = false;

  /// Column `c` at frequency w [rad/s] (held at the end values outside).
  [[nodiscard]] double at(size_t column, double frequency_rad_s) const;
};

/// Throws ConfigError with a JSON pointer below `field`: fewer than 2
/// frequencies ("<field>/<frequency key>"), a negative or non-finite one or
/// one not above the previous (".../<k>"), a column whose length differs from
/// the frequencies' or a non-finite value ("<field>/<column name>[/<k>]").
/// `frequency_key` is e.g. "frequency" (the key is then "frequency_rpm" or
/// "frequency_rad_s", as given) and `column_names` one per column.
void validate(const CoefficientTable& table, const std::string& field, const std::string& frequency_key,
              const std::vector<std::string>& column_names);

}  // namespace amb::model
