// Independent reference tests of the AMB linearisation (numerics/model/amb.hpp) and
// of its open-loop negative stiffness in the assembled model.
//
// Source of the formulas: Schweitzer & Maslen (eds.), "Magnetic Bearings",
// Springer 2009, ch. 2 (horseshoe magnet f = k i^2/g^2, k = mu0 N^2 A cos(a)/4;
// differential driving, ki = 4 k i0/g0^2, kx = 4 k i0^2/g0^3). The hand values
// below were evaluated with bc (20 digits), not with the code.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "rt/core/error.hpp"
#include "numerics/model/amb.hpp"
#include "numerics/model/analysis.hpp"
#include "numerics/model/fem.hpp"

namespace amb::model {
namespace {

MagnetGeometry hand_magnet() {
  MagnetGeometry m;
  m.turns = 200;
  m.pole_area_m2 = 1e-4;
  m.pole_half_angle_rad = 22.5 * kPi / 180.0;
  m.nominal_gap_m = 0.5e-3;
  m.bias_current_a = 1.0;
  return m;
}

// Hand values (bc -l):
//   k  = 4 pi 1e-7 * 200^2 * 1e-4 * cos(pi/8) / 4 = 1.16098126085576e-6 N m^2/A^2
//   ki = 4 k * 1 / (0.5e-3)^2                     = 18.5757001736922 N/A
//   kx = 4 k * 1^2 / (0.5e-3)^3                   = 37151.4003473843 N/m
constexpr double kHandK = 1.16098126085576e-6;
constexpr double kHandKi = 18.5757001736922;
constexpr double kHandKx = 37151.4003473843;

TEST(AmbLinearisation, MatchesTheHandValues) {
  const auto lin = linearise(hand_magnet());
  // 1e-12 relative: the hand values carry 15 digits; the code does the same
  // handful of multiplications (the only difference is rounding).
  EXPECT_NEAR(lin.k_force_n_m2_a2, kHandK, 1e-12 * kHandK);
  EXPECT_NEAR(lin.ki_n_a, kHandKi, 1e-12 * kHandKi);
  EXPECT_NEAR(lin.kx_n_m, kHandKx, 1e-12 * kHandKx);
  EXPECT_EQ(lin.bias_current_a, 1.0);
  EXPECT_EQ(lin.nominal_gap_m, 0.5e-3);
}

TEST(AmbLinearisation, MagnetForceSlopesAreTheLinearGains) {
  const auto lin = linearise(hand_magnet());
  const double g0 = 0.5e-3;
  EXPECT_EQ(magnet_force(lin, 0.0, 0.0), 0.0);  // centred, no control current
  // df/dx by central difference, h = 1e-4 g0. f(x,0) = kx x / (1 - u^2)^2,
  // u = x/g0 (exact, below), so f(h)/h = kx (1 + 2u^2 + ...): relative
  // truncation 2e-8, round-off ~ eps/u = 2e-12. Tolerance 1e-7.
  const double h = 1e-4 * g0;
  const double kx_fd = (magnet_force(lin, h, 0.0) - magnet_force(lin, -h, 0.0)) / (2 * h);
  EXPECT_NEAR(kx_fd, kHandKx, 1e-7 * kHandKx);
  // df/di: f(0, i) = k/g0^2 [(i0+i)^2 - (i0-i)^2] = 4 k i0 i / g0^2 = ki i is
  // exactly linear in i, for any i (the law of differential driving).
  const double di = 1e-4;
  const double ki_fd = (magnet_force(lin, 0.0, di) - magnet_force(lin, 0.0, -di)) / (2 * di);
  EXPECT_NEAR(ki_fd, kHandKi, 1e-8 * kHandKi);  // round-off of a difference of squares
  for (double i : {0.1, 0.5, 0.9})
    EXPECT_NEAR(magnet_force(lin, 0.0, i), kHandKi * i, 1e-12 * kHandKi) << i;
  // Sign: positive x (towards magnet 1) and positive i (into magnet 1) both
  // pull in +x (kx > 0 destabilising, Eq. 2 with f = kx x + ki i).
  EXPECT_GT(magnet_force(lin, 1e-5, 0.0), 0.0);
  EXPECT_GT(magnet_force(lin, 0.0, 0.1), 0.0);
  // Small (x, i) together. With u = x/g0, c = i/i0 the force is odd in
  // (u, c), so there is no second-order term; expanding,
  //   f g0^2/(k i0^2) = 4u + 4c + 8u^3 + 4c^2 u + 12 c u^2 + O(5),
  // and at u = c = 0.01 the cubic terms are 24e-6 / 0.08 = 3.0e-4 of the
  // linear ones: tolerance 5e-4.
  const double x = 0.01 * g0, i = 0.01;
  EXPECT_NEAR(magnet_force(lin, x, i), kHandKx * x + kHandKi * i, 5e-4 * (kHandKx * x + kHandKi * i));
}

TEST(AmbLinearisation, MagnetForceStiffensForLargeDisplacement) {
  const auto lin = linearise(hand_magnet());
  const double g0 = 0.5e-3;
  // Closed form at i = 0: 1/(g0-x)^2 - 1/(g0+x)^2 = 4 g0 x / (g0^2 - x^2)^2,
  // so f = kx x / (1 - u^2)^2.
  double prev_ratio = 1.0;
  for (double u : {0.05, 0.1, 0.25, 0.5, 0.75}) {
    const double x = u * g0;
    const double f = magnet_force(lin, x, 0.0);
    const double exact = kHandKx * x / std::pow(1 - u * u, 2);
    EXPECT_NEAR(f, exact, 1e-12 * exact) << u;
    // |f| grows faster than linearly: f / (kx x) > 1 and increasing.
    const double ratio = f / (kHandKx * x);
    EXPECT_GT(ratio, prev_ratio) << u;
    prev_ratio = ratio;
    EXPECT_NEAR(magnet_force(lin, -x, 0.0), -f, 1e-12 * std::abs(f)) << u;  // odd in x
  }
  EXPECT_NEAR(prev_ratio, 1.0 / std::pow(1 - 0.5625, 2), 1e-12);  // u = 0.75: 5.22x linear
}

TEST(AmbLinearisation, BadMagnetFieldsAreNamed) {
  const std::pair<void (*)(MagnetGeometry&), const char*> cases[] = {
      {[](MagnetGeometry& m) { m.turns = 0; }, "/turns"},
      {[](MagnetGeometry& m) { m.turns = -3; }, "/turns"},
      {[](MagnetGeometry& m) { m.pole_area_m2 = 0.0; }, "/pole_area_m2"},
      {[](MagnetGeometry& m) { m.nominal_gap_m = -1e-3; }, "/nominal_gap_m"},
      {[](MagnetGeometry& m) { m.bias_current_a = 0.0; }, "/bias_current_a"},
      {[](MagnetGeometry& m) { m.pole_half_angle_rad = 0.5 * kPi; }, "/pole_half_angle_rad"},
      {[](MagnetGeometry& m) { m.pole_half_angle_rad = -0.1; }, "/pole_half_angle_rad"},
  };
  for (const auto& [mutate, field] : cases) {
    auto m = hand_magnet();
    mutate(m);
    try {
      (void)linearise(m);
      ADD_FAILURE() << "no error for " << field;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), field);
    }
  }
}

// A short stiff shaft levitated by two AMBs (no other support).
RotorDescription levitated_rotor(const Amb& a1, const Amb& a2) {
  RotorDescription r;
  r.materials = {Material{"steel", 7850.0, 2.1e11, 0.3}};
  r.sections = {ShaftSection{0.3, 0.05, 0.0, "steel", 6}};
  r.ambs = {a1, a2};
  return r;
}

Amb amb_at(double z) {
  Amb a;
  a.actuator_position_m = z;
  a.sensor_position_m = z;
  return a;
}

TEST(AmbInModel, MagnetGeometryGainsReachTheModel) {
  Amb a1 = amb_at(0.03), a2 = amb_at(0.27);
  a1.magnet = hand_magnet();
  a2.kx_n_m = 1e5;  // explicit values take precedence over a magnet
  a2.ki_n_a = 40.0;
  a2.magnet = hand_magnet();
  const auto m = assemble(levitated_rotor(a1, a2));
  ASSERT_EQ(m.amb_kx_n_m.size(), 2u);
  EXPECT_NEAR(m.amb_kx_n_m[0], kHandKx, 1e-12 * kHandKx);
  EXPECT_NEAR(m.amb_ki_n_a[0], kHandKi, 1e-12 * kHandKi);
  EXPECT_EQ(m.amb_kx_n_m[1], 1e5);
  EXPECT_EQ(m.amb_ki_n_a[1], 40.0);
  const int n1 = m.amb_actuator_nodes[0];
  EXPECT_NEAR(m.K_amb(m.dof_x(n1), m.dof_x(n1)), -kHandKx, 1e-12 * kHandKx);
  EXPECT_NEAR(m.amb_current_input()(m.dof_y(n1), 2), kHandKi, 1e-12 * kHandKi);
}

TEST(AmbInModel, BadMagnetIsNamedUnderTheAmb) {
  Amb a1 = amb_at(0.03), a2 = amb_at(0.27);
  a1.kx_n_m = 1e5;
  a1.ki_n_a = 40.0;
  a2.magnet = hand_magnet();
  a2.magnet->turns = 0;
  try {
    (void)assemble(levitated_rotor(a1, a2));
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/ambs/1/magnet/turns");
  }
}

TEST(AmbInModel, OpenLoopRigidModesAreUnstableWithTheRigidBodyRates) {
  // Rigid rotor, m = rho pi/4 d^2 L = 4.6247 kg, on two negative springs
  // -kx at a = +-0.12 m from the centre:
  //   translation  lambda = -2 kx / m,
  //   tilt         lambda = -2 kx a^2 / Id,  Id = m L^2/12 + rho I L
  //                (the last term: rotary inertia of the cross-sections).
  // The shaft is flexible, but its first free-free mode (22.4 * 64.65 / 0.09
  // = 1.6e4 rad/s) is ~60x the rigid rates, so coupling shifts them by
  // O((w_rigid/w_flex)^2) ~ 3e-4: tolerance 1e-3.
  const double kx = 1e5, L = 0.3, d = 0.05, rho = 7850.0, a = 0.12;
  Amb a1 = amb_at(0.15 - a), a2 = amb_at(0.15 + a);
  a1.kx_n_m = a2.kx_n_m = kx;
  a1.ki_n_a = a2.ki_n_a = 40.0;
  const auto m = assemble(levitated_rotor(a1, a2));
  const double mass = rho * kPi / 4 * d * d * L;
  const double Id = mass * L * L / 12 + rho * kPi * std::pow(d, 4) / 64 * L;
  const double w_trans = std::sqrt(2 * kx / mass), w_tilt = std::sqrt(2 * kx * a * a / Id);
  const auto pm = planar_modes(m, Boundary::kAmbLevitated);
  // planar_modes is sorted by eigenvalue: the tilt (more negative) first,
  // returned as -sqrt(-lambda).
  ASSERT_GT(w_tilt, w_trans);
  EXPECT_NEAR(pm.omega_rad_s(0), -w_tilt, 1e-3 * w_tilt);
  EXPECT_NEAR(pm.omega_rad_s(1), -w_trans, 1e-3 * w_trans);
  EXPECT_GT(pm.omega_rad_s(2), 0.0);
  // Without the AMB stiffness it is a free-free rotor: two zero modes.
  const auto ff = planar_modes(m, Boundary::kFreeFree);
  EXPECT_LT(std::abs(ff.omega_rad_s(1)), 1e-3 * w_trans);

  // The first-order form has the real pole pairs +-sqrt(-lambda): the
  // positive ones are the unstable open-loop modes, no whirl, zeta = -1.
  const auto dm = damped_modes(m, Boundary::kAmbLevitated, 0.0);
  int unstable = 0;
  for (const auto& md : dm) {
    if (md.eigenvalue.real() > 0.0 && md.eigenvalue.imag() == 0.0) {
      ++unstable;
      EXPECT_EQ(md.whirl, Whirl::kNone);
      EXPECT_NEAR(md.zeta, -1.0, 1e-9);
      const double r = md.eigenvalue.real();
      EXPECT_TRUE(std::abs(r - w_trans) < 1e-3 * w_trans || std::abs(r - w_tilt) < 1e-3 * w_tilt) << r;
    }
  }
  EXPECT_EQ(unstable, 4);  // translation and tilt, in x and in y
}

}  // namespace
}  // namespace amb::model
