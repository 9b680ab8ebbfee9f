// Single-frequency estimation of a sampled sinusoid: the "single-bin
// transform" of the FRF campaign (paper section 2.3), done as a least-squares
// fit rather than a DFT bin.
//
// Why a fit and not a DFT bin: the DFT at frequency f of a record that does
// not hold a whole number of periods leaks the sinusoid's own negative-
// frequency image into the estimate (the paper's 0.9 Hz over 0.9 s holds 0.81
// of a period). The three-parameter fit (IEEE 1057)
//     x_n = a cos(w n T) + b sin(w n T) + c
// is exact for a steady sinusoid whatever the record length, equals the DFT
// bin when the record holds whole periods, and its residual is the noise
// estimate. The phasor is X = a - j b, so x_n = Re(X e^{j w n T}) + c.
//
// The accumulator takes one sample per tick in O(channels) and keeps the
// 3x3 normal equations (shared by every channel) and the right-hand sides:
// the campaign feeds it while the record runs, without storing the record.
// Basis values come from the tick index n (cos/sin of the reduced phase), so
// a record of any length stays as accurate as one period.
#pragma once

#include <array>
#include <cmath>
#include <complex>
#include <cstdint>

#include "rt/core/units.hpp"

namespace amb::ident {

template <int Channels>
class SineFit {
 public:
  /// w_rad_per_sample = 2 pi f T.
  explicit SineFit(double frequency_hz = 0.0, double ts_s = 1e-4) : f_(frequency_hz), ts_(ts_s) {}

  /// Sample of every channel at tick n (any integers, the same reference for
  /// all channels and records that are compared).
  void add(std::int64_t n, const std::array<double, Channels>& x) noexcept {
    const double cycles = f_ * ts_ * static_cast<double>(n);
    add_phase(2.0 * kPi * (cycles - std::floor(cycles)), x);
  }

  /// Sample at a given phase of the reference (the rotor angle of a
  /// tracking analysis: basis cos(theta), sin(theta), 1).
  void add_phase(double phase_rad, const std::array<double, Channels>& x) noexcept {
    const double c = std::cos(phase_rad), s = std::sin(phase_rad);
    const double basis[3] = {c, s, 1.0};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) ata_[i][j] += basis[i] * basis[j];
    for (int k = 0; k < Channels; ++k) {
      for (int i = 0; i < 3; ++i) atb_[k][i] += basis[i] * x[k];
      xx_[k] += x[k] * x[k];
    }
    ++count_;
  }

  struct Result {
    std::array<std::complex<double>, Channels> phasor{};  ///< X = a - j b
    std::array<double, Channels> offset{};                ///< c
    std::array<double, Channels> residual_rms{};          ///< sqrt(SSR / (N - 3))
    std::array<double, Channels> coherence{};             ///< fitted sine power / (sine + residual) power
    std::int64_t samples = 0;
  };

  /// Solves the normal equations (Cholesky of the 3x3; well conditioned for
  /// records of half a period and more). Needs >= 4 samples.
  [[nodiscard]] Result solve() const noexcept {
    Result r;
    r.samples = count_;
    // Cholesky of the symmetric 3x3.
    double L[3][3] = {};
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j <= i; ++j) {
        double v = ata_[i][j];
        for (int k = 0; k < j; ++k) v -= L[i][k] * L[j][k];
        L[i][j] = i == j ? std::sqrt(std::fmax(v, 1e-300)) : v / L[j][j];
      }
    for (int ch = 0; ch < Channels; ++ch) {
      double z[3], p[3];
      for (int i = 0; i < 3; ++i) {
        double v = atb_[ch][i];
        for (int k = 0; k < i; ++k) v -= L[i][k] * z[k];
        z[i] = v / L[i][i];
      }
      for (int i = 2; i >= 0; --i) {
        double v = z[i];
        for (int k = i + 1; k < 3; ++k) v -= L[k][i] * p[k];
        p[i] = v / L[i][i];
      }
      r.phasor[ch] = {p[0], -p[1]};
      r.offset[ch] = p[2];
      // SSR = x'x - p' A'b (normal equations).
      const double ssr = std::fmax(0.0, xx_[ch] - (p[0] * atb_[ch][0] + p[1] * atb_[ch][1] + p[2] * atb_[ch][2]));
      const double dof = static_cast<double>(count_ > 3 ? count_ - 3 : 1);
      r.residual_rms[ch] = std::sqrt(ssr / dof);
      const double sine_power = 0.5 * std::norm(r.phasor[ch]);
      const double noise_power = ssr / static_cast<double>(count_ > 0 ? count_ : 1);
      r.coherence[ch] = sine_power + noise_power > 0 ? sine_power / (sine_power + noise_power) : 0.0;
    }
    return r;
  }

  [[nodiscard]] std::int64_t samples() const noexcept { return count_; }
  [[nodiscard]] double frequency_hz() const noexcept { return f_; }

 private:
  double f_ = 0.0, ts_ = 1e-4;
  double ata_[3][3] = {};
  std::array<std::array<double, 3>, Channels> atb_{};
  std::array<double, Channels> xx_{};
  std::int64_t count_ = 0;
};

}  // namespace amb::ident
