// Torsional and axial models (numerics/model/torsion.hpp) against closed forms.
#include <gtest/gtest.h>

#include <cmath>

#include "numerics/model/torsion.hpp"
#include "rt/core/units.hpp"

namespace amb::model {
namespace {

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

// A uniform free-free steel shaft, 1 m x 20 mm, 300 elements: torsional modes
// (n pi / L) sqrt(G / rho), axial (n pi / L) sqrt(E / rho), n = 1..3, after
// the rigid mode (0). Consistent linear elements are high by (k h)^2 / 24,
// k = n pi / L, h = L/300: 4.1e-5 at n = 3, inside the 1e-4.
TEST(Torsion, FreeFreeUniformShaftMatchesTheClosedForm) {
  RotorDescription r;
  r.materials.push_back({"steel", 7850.0, 2.1e11, 0.3});
  r.sections.push_back({1.0, 0.02, 0.0, "steel", 300});
  const auto modes = torsional_axial_modes(assemble_torsional_axial(r));
  const double G = 2.1e11 / 2.6;
  // The rigid modes: zero up to the eigensolver's rounding, eps x the largest
  // eigenvalue (~1e12 rad^2/s^2) under the square root: < 1e-5 of the first mode.
  EXPECT_LT(modes.torsional_rad_s(0), 1e-5 * modes.torsional_rad_s(1));
  EXPECT_LT(modes.axial_rad_s(0), 1e-5 * modes.axial_rad_s(1));
  for (int n = 1; n <= 3; ++n) {
    EXPECT_LT(rel(modes.torsional_rad_s(n), n * kPi * std::sqrt(G / 7850.0)), 1e-4) << n;
    EXPECT_LT(rel(modes.axial_rad_s(n), n * kPi * std::sqrt(2.1e11 / 7850.0)), 1e-4) << n;
  }
}

// Two disks on a shaft of negligible inertia (density 1e-6 kg/m^3: its polar
// inertia is 1e-14 of the disks'), free-free: the one torsional mode is
// sqrt(k (I1 + I2) / (I1 I2)), k = G J / L (the element stiffness is exact for
// a uniform shaft, so only rounding remains; 1e-4 is the bound). With
// the coupling's torsional spring k_c at the first disk and the second disk
// removed, a single disk on two springs in series: sqrt(k k_c / ((k + k_c) I2)).
TEST(Torsion, TwoDiskSystemMatchesTheClosedForm) {
  RotorDescription r;
  r.materials.push_back({"light", 1e-6, 2.1e11, 0.3});
  r.sections.push_back({0.5, 0.01, 0.0, "light", 10});
  const double I1 = 2e-3, I2 = 5e-3;
  Disk d;
  d.mass_kg = 1.0;
  d.diametral_inertia_kg_m2 = 1e-3;
  d.polar_inertia_kg_m2 = I1;
  r.disks.push_back(d);
  d.position_m = 0.5;
  d.polar_inertia_kg_m2 = I2;
  r.disks.push_back(d);
  const double k = 2.1e11 / 2.6 * kPi / 32 * std::pow(0.01, 4) / 0.5;
  auto modes = torsional_axial_modes(assemble_torsional_axial(r));
  EXPECT_LT(modes.torsional_rad_s(0), 1e-5 * modes.torsional_rad_s(1));
  EXPECT_LT(rel(modes.torsional_rad_s(1), std::sqrt(k * (I1 + I2) / (I1 * I2))), 1e-4);

  r.disks.erase(r.disks.begin());
  Coupling c;
  c.k_torsional_nm_rad = 0.5 * k;
  r.coupling = c;
  modes = torsional_axial_modes(assemble_torsional_axial(r));
  EXPECT_LT(rel(modes.torsional_rad_s(0), std::sqrt(k * c.k_torsional_nm_rad / ((k + c.k_torsional_nm_rad) * I2))),
            1e-4);
}

}  // namespace
}  // namespace amb::model
