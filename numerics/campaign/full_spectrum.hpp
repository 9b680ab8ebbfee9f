// The full spectrum of an orbit (issue 16's cascade): the complex DFT of
// z = x + j y, which separates the two directions of whirl. A circular orbit
// turning with the spin, z = r e^{j w t}, has all its energy at +w; one turning
// against it, z = r e^{-j w t}, at -w; an ellipse has both (its forward and
// backward circular parts, the 1x tracker's |X + jY| / 2 and |X - jY| / 2).
//
// Window: periodic Hann, w_n = 0.5 - 0.5 cos(2 pi n / N), over the block as
// it is -- the run-up's tracking blocks span whole revolutions, so the 1x
// line sits on bin k0 = revolutions and the Hann main lobe covers only
// k0 - 1 .. k0 + 1: a forward circle leaves the negative side empty to
// rounding. No zero padding (it would interpolate between bins and spread
// the main lobe's tails to both sides). Amplitudes are |Z_k| / sum(w), so a
// circle of radius r on a bin reads r there (and r/2 on its neighbours).
//
// A pure function, off the real-time path: it allocates (Eigen's FFT, any N).
#pragma once

#include <vector>

namespace amb::campaign {

/// One full spectrum: amplitude [m] at frequencies k df_hz for k = -bins .. bins.
struct FullSpectrum {
  double df_hz = 0.0;              ///< bin spacing fs / N
  int bins = 0;                    ///< per side; 2 bins + 1 amplitudes
  std::vector<float> amplitude_m;  ///< k = -bins first; float32 (what is stored)
};

/// The full spectrum of x + j y (samples at fs_hz, N = x.size() >= 4), bins up
/// to max_hz on either side (at most N/2 - 1). Throws std::invalid_argument for
/// N < 4, x and y of different sizes, fs_hz <= 0 or max_hz <= 0.
FullSpectrum full_spectrum(const std::vector<double>& x_m, const std::vector<double>& y_m, double fs_hz,
                           double max_hz);

/// The same spectrum in double precision, k = -bins .. bins (for tests and
/// for callers that do not store it).
std::vector<double> full_spectrum_amplitudes(const std::vector<double>& x_m, const std::vector<double>& y_m,
                                             double fs_hz, double max_hz, double* df_hz, int* bins);

}  // namespace amb::campaign
