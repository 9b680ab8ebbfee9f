#include "numerics/campaign/full_spectrum.hpp"

#include <cmath>
#include <complex>
#include <stdexcept>
#include <unsupported/Eigen/FFT>

#include "rt/core/units.hpp"

namespace amb::campaign {

std::vector<double> full_spectrum_amplitudes(const std::vector<double>& x, const std::vector<double>& y, double fs_hz,
                                             double max_hz, double* df_hz, int* bins) {
  const size_t n = x.size();
  if (n < 4 || y.size() != n) throw std::invalid_argument("full_spectrum: needs x and y of one size >= 4");
  if (!(fs_hz > 0) || !(max_hz > 0)) throw std::invalid_argument("full_spectrum: fs_hz and max_hz must be > 0");
  std::vector<std::complex<double>> z(n), spectrum;
  double wsum = 0;
  for (size_t i = 0; i < n; ++i) {
    const double w = 0.5 - 0.5 * std::cos(2 * kPi * static_cast<double>(i) / static_cast<double>(n));
    z[i] = w * std::complex<double>(x[i], y[i]);
    wsum += w;
  }
  Eigen::FFT<double> fft;
  fft.fwd(spectrum, z);
  const double df = fs_hz / static_cast<double>(n);
  const int half = static_cast<int>(n / 2) - 1;
  const int b = std::min(half, static_cast<int>(std::floor(max_hz / df)));
  std::vector<double> a(static_cast<size_t>(2 * b + 1));
  for (int k = -b; k <= b; ++k) {
    const size_t idx = static_cast<size_t>(k >= 0 ? k : static_cast<int>(n) + k);
    a[static_cast<size_t>(k + b)] = std::abs(spectrum[idx]) / wsum;
  }
  if (df_hz) *df_hz = df;
  if (bins) *bins = b;
  return a;
}

FullSpectrum full_spectrum(const std::vector<double>& x, const std::vector<double>& y, double fs_hz, double max_hz) {
  FullSpectrum s;
  const std::vector<double> a = full_spectrum_amplitudes(x, y, fs_hz, max_hz, &s.df_hz, &s.bins);
  s.amplitude_m.assign(a.begin(), a.end());
  return s;
}

}  // namespace amb::campaign
