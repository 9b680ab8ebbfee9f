// Shared pieces of the plant tests: a textbook oscillator as a ModalSystem,
// the paper rig, a discrete PD law that levitates it, and a least-squares fit
// of a sinusoid's complex amplitude.
#pragma once

#include <array>
#include <cmath>
#include <vector>

#include "rt/core/types.hpp"
#include "numerics/model/fem.hpp"
#include "numerics/model/presets.hpp"
#include "rt/plant/modal_system.hpp"

namespace amb::plant::test_support {

/// m x'' + c x' + k x = ki i + F: one channel, one node (x only).
struct Oscillator {
  double m = 2.0, k = 8.0e4, c = 8.0, ki = 3.0;  // wn = 200 rad/s, zeta = 0.01
  [[nodiscard]] double wn() const { return std::sqrt(k / m); }
  [[nodiscard]] double zeta() const { return c / (2 * std::sqrt(k * m)); }
  [[nodiscard]] double wd() const { return wn() * std::sqrt(1 - zeta() * zeta()); }
  [[nodiscard]] ModalSystem system() const {
    ModalSystem s;
    s.M = Mat::Constant(1, 1, m);
    s.K = Mat::Constant(1, 1, k);
    s.C = Mat::Constant(1, 1, c);
    s.G = Mat::Zero(1, 1);
    s.actuator_disp = Mat::Ones(1, 1);
    s.sensor_disp = Mat::Ones(1, 1);
    s.ki_n_a = Vec::Constant(1, ki);
    s.monitored_disp = Mat::Zero(0, 1);
    s.force_x = Mat::Ones(1, 1);
    s.force_y = Mat::Zero(1, 1);
    return s;
  }
};

inline const model::FemModel& paper_fem() {
  static const model::FemModel fem = model::assemble(model::paper_rig());
  return fem;
}

/// Discrete PD on the four sensors, per channel (decentralised), with a
/// first-order filtered derivative:
///   v[k] = a v[k-1] + (1 - a) (y[k] - y[k-1]) / T,   i[k] = -(kp y[k] + kd v[k]).
/// Gains for the paper rig: kp ki - kx = 1e5 N/m net stiffness, kd ki =
/// 100 N s/m, derivative filter at 1.5 kHz. Chosen from the spectral radius
/// of the exact discrete closed loop (engine matrices + this law) over
/// 0..10,000 rpm: <= 0.9976 everywhere (slowest mode ~83 Hz, decay time
/// ~40 ms), whereas the preset's 2.5e5 N/m / 60 N s/m is unstable with the
/// non-collocated sensors (first bending mode at ~78 Hz, radius 1.0009).
struct DiscretePd {
  double kp = 0, kd = 0, a = 0, ts = 1e-4;
  std::array<double, 4> y_prev{}, v{};
  static DiscretePd paper_rig(double ts = 1e-4) {
    const auto& fem = paper_fem();
    DiscretePd pd;
    const double ki = fem.amb_ki_n_a[0], kx = fem.amb_kx_n_m[0];
    pd.kp = (1.0e5 + kx) / ki;
    pd.kd = 100.0 / ki;
    pd.ts = ts;
    pd.a = std::exp(-2 * kPi * 1500.0 * ts);
    return pd;
  }
  /// Frequency response of the law at z = e^{i w T}: i = -C(z) y.
  [[nodiscard]] cdouble response(double w) const {
    const cdouble zi = std::exp(cdouble(0, -w * ts));
    const cdouble deriv = (1 - a) * (1.0 - zi) / ts / (1.0 - a * zi);
    return kp + kd * deriv;
  }
  std::array<double, 4> step(const std::array<double, 4>& y) {
    std::array<double, 4> i{};
    for (size_t c = 0; c < 4; ++c) {
      v[c] = a * v[c] + (1 - a) * (y[c] - y_prev[c]) / ts;
      y_prev[c] = y[c];
      i[c] = -(kp * y[c] + kd * v[c]);
    }
    return i;
  }
};

/// Least-squares fit of x_k = Re{X e^{i w t_k}} (+ a constant), returns X.
inline cdouble fit_phasor(const std::vector<double>& t, const std::vector<double>& x, double w) {
  Mat A(static_cast<Eigen::Index>(t.size()), 3);
  Vec b(static_cast<Eigen::Index>(t.size()));
  for (size_t k = 0; k < t.size(); ++k) {
    const auto r = static_cast<Eigen::Index>(k);
    A(r, 0) = std::cos(w * t[k]);
    A(r, 1) = std::sin(w * t[k]);
    A(r, 2) = 1.0;
    b(r) = x[k];
  }
  const Vec p = A.colPivHouseholderQr().solve(b);
  return {p(0), -p(1)};  // a cos + b sin = Re{(a - i b) e^{i w t}}
}

}  // namespace amb::plant::test_support
