// Frequency response data and the multivariable estimate of paper Eq. (6)-(8).
//
// With one experiment per input (input j excited, all inputs and outputs
// measured), the phasors at the excitation frequency form U (inputs x
// experiments) and Y (outputs x experiments), and Y = G U for a linear plant
// whatever the feedback that produced u. Hence G = Y U^+ (the pseudo-inverse,
// least squares when there are more experiments than inputs). In closed loop
// every input moves in every experiment, so U is full, not diagonal: this is
// why the campaign measures u rather than assuming it equals the excitation.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "rt/core/types.hpp"

namespace amb::ident {

struct FrfData {
  std::vector<double> frequencies_hz;
  std::vector<CMat> G;           ///< outputs x inputs per frequency
  std::vector<Mat> coherence;    ///< per element, 0..1 (empty when unknown)
  std::vector<Mat> std_error;    ///< standard error of |G| per element (empty when unknown)
};

/// G = Y U^+ by complete orthogonal decomposition. Throws NumericError when U
/// is rank deficient (an input was not excited).
CMat estimate_frf(const CMat& U, const CMat& Y);

/// The entries compared in validation: outputs x inputs index pairs.
using Pairs = std::vector<std::pair<int, int>>;

/// Root-mean-square error of `model` against `measured` over the pairs and
/// frequencies: magnitude in dB (20 log10 |Gm / G|) and phase in degrees
/// (arg(Gm / G), wrapped to +-180).
/// With `weights` ([frequency][pair], e.g. 1 / the measurement's relative
/// standard error, 0 = not counted) the RMS values are weighted,
/// sqrt(sum w^2 e^2 / sum w^2): the error in units of what the measurement can
/// resolve, so noisy points (anti-resonances, low coherence) do not hide a
/// systematic error or its removal. max_* are over the counted points.
struct FrfError {
  double rms_db = 0.0;
  double rms_deg = 0.0;
  double max_db = 0.0;
  double max_deg = 0.0;
  long points = 0;
};
FrfError frf_error(const std::vector<CMat>& model, const std::vector<CMat>& measured, const Pairs& pairs,
                   const std::vector<std::vector<double>>& weights = {});

}  // namespace amb::ident
