#include "numerics/model/amb.hpp"

#include <cmath>

#include "rt/core/error.hpp"

namespace amb::model {

AmbLinearisation linearise(const MagnetGeometry& m) {
  if (m.turns <= 0) throw ConfigError("/turns", "must be a positive number of turns");
  if (!(m.pole_area_m2 > 0)) throw ConfigError("/pole_area_m2", "must be > 0");
  if (!(m.nominal_gap_m > 0)) throw ConfigError("/nominal_gap_m", "must be > 0");
  if (!(m.bias_current_a > 0)) throw ConfigError("/bias_current_a", "must be > 0");
  if (!(m.pole_half_angle_rad >= 0 && m.pole_half_angle_rad < 0.5 * kPi))
    throw ConfigError("/pole_half_angle_rad", "must be in [0, pi/2)");
  AmbLinearisation lin;
  const double n = static_cast<double>(m.turns);
  lin.k_force_n_m2_a2 = kMu0 * n * n * m.pole_area_m2 * std::cos(m.pole_half_angle_rad) / 4.0;
  lin.bias_current_a = m.bias_current_a;
  lin.nominal_gap_m = m.nominal_gap_m;
  const double g0 = m.nominal_gap_m, i0 = m.bias_current_a;
  lin.ki_n_a = 4.0 * lin.k_force_n_m2_a2 * i0 / (g0 * g0);
  lin.kx_n_m = 4.0 * lin.k_force_n_m2_a2 * i0 * i0 / (g0 * g0 * g0);
  return lin;
}

double magnet_force(const AmbLinearisation& lin, double x, double i) {
  const double g0 = lin.nominal_gap_m, i0 = lin.bias_current_a;
  const double a = (i0 + i) / (g0 - x), b = (i0 - i) / (g0 + x);
  return lin.k_force_n_m2_a2 * (a * a - b * b);
}

AmbLinearisation amb_gains(const Amb& a) {
  AmbLinearisation lin;
  if (a.magnet) lin = linearise(*a.magnet);
  if (a.kx_n_m) lin.kx_n_m = *a.kx_n_m;
  if (a.ki_n_a) lin.ki_n_a = *a.ki_n_a;
  return lin;
}

AmbLinearisation linearise_at(const AmbLinearisation& lin, double x, double i) {
  AmbLinearisation out = lin;
  const double k = lin.k_force_n_m2_a2, g0 = lin.nominal_gap_m, i0 = lin.bias_current_a;
  const double gm = g0 - x, gp = g0 + x;
  out.kx_n_m = 2 * k * ((i0 + i) * (i0 + i) / (gm * gm * gm) + (i0 - i) * (i0 - i) / (gp * gp * gp));
  out.ki_n_a = 2 * k * ((i0 + i) / (gm * gm) + (i0 - i) / (gp * gp));
  return out;
}

double current_for_force(const AmbLinearisation& lin, double x, double f) {
  const double k = lin.k_force_n_m2_a2, g0 = lin.nominal_gap_m, i0 = lin.bias_current_a;
  const double a = 1.0 / ((g0 - x) * (g0 - x)), b = 1.0 / ((g0 + x) * (g0 + x));
  // (a - b) i^2 + 2 i0 (a + b) i + (a - b) i0^2 - f/k = 0; B > 0, root near 0:
  // i = -2C / (B + sqrt(B^2 - 4AC)).
  const double A = a - b, B = 2 * i0 * (a + b), C = A * i0 * i0 - f / k;
  const double disc = B * B - 4 * A * C;
  if (!(disc >= 0)) throw NumericError("current_for_force: no current gives this force at this gap");
  return -2 * C / (B + std::sqrt(disc));
}

}  // namespace amb::model
