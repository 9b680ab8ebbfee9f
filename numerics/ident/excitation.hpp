// Excitation signals of the FRF campaigns: the stepped-sine frequency grid
// and Schroeder-phased multisines (paper section 2.3 uses stepped sines; the
// multisine measures many frequencies per record).
//
// A multisine must hold a whole number of periods of every tone in its
// analysis window, or the tones leak into each other: its tones sit on the
// bins k / (M T) of a period of M samples, and the record plays whole
// periods. Schroeder phases phi_k = -pi k (k - 1) / K keep the crest factor
// low (about 1.7 for a flat spectrum instead of sqrt(2 K) for equal phases),
// so each tone gets more amplitude under the same current peak.
#pragma once

#include <vector>

namespace amb::ident {

enum class Spacing { kLog, kLinear };

/// count frequencies from start to stop (inclusive), log or linearly spaced.
/// Throws ConfigError (/start_hz, /stop_hz, /count) for start <= 0, stop <
/// start, count < 1.
std::vector<double> frequency_grid(double start_hz, double stop_hz, int count, Spacing spacing);

struct Multisine {
  int period_samples = 0;           ///< M
  std::vector<int> bins;            ///< tone k at bins[k] / (M T)
  std::vector<double> phases_rad;   ///< Schroeder phases
  std::vector<double> table;        ///< one period, scaled to peak |x| = 1
  double crest_factor = 0.0;        ///< peak / rms of the unscaled sum
  double tone_amplitude = 0.0;      ///< each tone's amplitude in `table` (peak = 1)
};

/// A multisine of period M samples with tones at the given bins (1 <= bin <
/// M / 2, distinct). Throws ConfigError.
Multisine schroeder_multisine(int period_samples, const std::vector<int>& bins);

}  // namespace amb::ident
