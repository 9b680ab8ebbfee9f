// Synthetic test plants for the design tests (seeded, reproducible).
#pragma once

#include <cmath>
#include <random>

#include "rt/core/types.hpp"

namespace amb::design::testing {

/// Block-diagonal modal system in (position, velocity) companion form, the
/// badly scaled form a FEM model arrives in: each block
///   [0 1; -w^2 -2 zeta w]  with w^2 up to ~6e7 next to the 1.
/// Natural frequencies log-spaced from f_lo_hz to f_hi_hz, damping ratios
/// log-spaced from zeta_hi down to zeta_lo. B acts on velocities, C reads
/// positions, entries N(0,1) times magnitudes spread over 3 (B) and 2 (C)
/// decades, like mode-shape values times current gain / modal mass.
inline StateSpace modal_companion(int n_modes, int nu, int ny, unsigned seed,
                                  double f_lo_hz = 8.0, double f_hi_hz = 1200.0,
                                  double zeta_hi = 0.05, double zeta_lo = 0.003) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> nd(0.0, 1.0);
  std::uniform_real_distribution<double> ud(0.0, 1.0);
  const int n = 2 * n_modes;
  StateSpace s;
  s.A = Mat::Zero(n, n);
  s.B = Mat::Zero(n, nu);
  s.C = Mat::Zero(ny, n);
  s.D = Mat::Zero(ny, nu);
  for (int i = 0; i < n_modes; ++i) {
    const double t = n_modes > 1 ? static_cast<double>(i) / (n_modes - 1) : 0.0;
    const double w = 2 * kPi * f_lo_hz * std::pow(f_hi_hz / f_lo_hz, t);
    const double z = zeta_hi * std::pow(zeta_lo / zeta_hi, t);
    s.A(2 * i, 2 * i + 1) = 1.0;
    s.A(2 * i + 1, 2 * i) = -w * w;
    s.A(2 * i + 1, 2 * i + 1) = -2 * z * w;
    for (int j = 0; j < nu; ++j) s.B(2 * i + 1, j) = nd(gen) * std::pow(10.0, 3 * ud(gen));
    for (int k = 0; k < ny; ++k) s.C(k, 2 * i) = nd(gen) * std::pow(10.0, -2 * ud(gen));
  }
  return s;
}

/// Random similarity transform of a system (seeded), well conditioned-ish.
inline StateSpace similarity(const StateSpace& s, unsigned seed, Mat* T_out = nullptr) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> nd(0.0, 1.0);
  const auto n = s.A.rows();
  Mat T = Mat::Identity(n, n);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) T(i, j) += 0.3 * nd(gen);
  const Mat Ti = T.inverse();
  StateSpace o;
  o.A = Ti * s.A * T;
  o.B = Ti * s.B;
  o.C = s.C * T;
  o.D = s.D;
  if (T_out) *T_out = T;
  return o;
}

/// The modal companion system seen in "physical" FEM coordinates: state
/// [q; q'] with q = Phi eta, Phi = I + 0.3 N(0,1) (seeded), as a FEM model
/// M q'' + C q' + K q = F u arrives. Input: a system from modal_companion()
/// (states interleaved eta_1, eta_1', eta_2, ...).
inline StateSpace fem_like(const StateSpace& mc, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> nd(0.0, 1.0);
  const auto n = mc.A.rows(), m = n / 2;
  Mat P = Mat::Zero(n, n);  // [eta; eta'] = P [interleaved]
  for (Eigen::Index i = 0; i < m; ++i) {
    P(i, 2 * i) = 1.0;
    P(m + i, 2 * i + 1) = 1.0;
  }
  Mat Phi = Mat::Identity(m, m);
  for (Eigen::Index i = 0; i < m; ++i)
    for (Eigen::Index j = 0; j < m; ++j) Phi(i, j) += 0.3 * nd(gen);
  Mat T = Mat::Zero(n, n);  // x_phys = T x_interleaved
  T.topLeftCorner(m, m) = Phi;
  T.bottomRightCorner(m, m) = Phi;
  T = T * P;
  const Mat Ti = T.inverse();
  StateSpace o;
  o.A = T * mc.A * Ti;
  o.B = T * mc.B;
  o.C = mc.C * Ti;
  o.D = mc.D;
  return o;
}

/// Random stable, well-scaled system (seeded): eigenvalues in [-5, -0.5] plus
/// a few lightly damped pairs.
inline StateSpace random_stable(int n, int nu, int ny, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> nd(0.0, 1.0);
  std::uniform_real_distribution<double> ud(0.0, 1.0);
  Mat Ad = Mat::Zero(n, n);
  int i = 0;
  while (i < n) {
    if (i + 1 < n && ud(gen) < 0.6) {
      const double w = 0.5 + 10 * ud(gen), sig = -(0.05 + 0.5 * ud(gen));
      Ad(i, i) = sig; Ad(i + 1, i + 1) = sig; Ad(i, i + 1) = w; Ad(i + 1, i) = -w;
      i += 2;
    } else {
      Ad(i, i) = -(0.5 + 4.5 * ud(gen));
      i += 1;
    }
  }
  StateSpace s;
  s.A = Ad;
  s.B = Mat(n, nu);
  s.C = Mat(ny, n);
  s.D = Mat::Zero(ny, nu);
  for (int r = 0; r < n; ++r) for (int c = 0; c < nu; ++c) s.B(r, c) = nd(gen);
  for (int r = 0; r < ny; ++r) for (int c = 0; c < n; ++c) s.C(r, c) = nd(gen);
  return similarity(s, seed + 1000);
}

}  // namespace amb::design::testing
