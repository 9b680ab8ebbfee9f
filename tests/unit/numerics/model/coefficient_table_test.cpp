// Frequency-tabulated support coefficients (numerics/model/coefficient_table.hpp,
// numerics/model/fem.hpp K(b, w), numerics/model/analysis.hpp CoefficientEvaluation).
//
// References, none produced by the code under test:
//  - the interpolants by hand: linear y0 + t (y1 - y0); PCHIP on x = [0, 1, 2],
//    y = [0, 1, 4] (secants 1 and 3): inside slope (w1 + w2)/(w1/1 + w2/3) with
//    w1 = w2 = 3, i.e. 1.5; end slopes by the three-point rule ((2h0 + h1) d0 -
//    h0 d1)/(h0 + h1) = 0 at x = 0 and (3*3 - 1)/2 = 4 at x = 2; the Hermite
//    cubic then gives 0.5*0 + 0.125*0 + 0.5*1 - 0.125*1.5 = 0.3125 at x = 0.5
//    and 0.5*1 + 0.125*1.5 + 0.5*4 - 0.125*4 = 2.1875 at x = 1.5;
//  - the "hand computation" of the must-show: the same rotor with
//    constant coefficients interpolated by hand (in this file) at the speed,
//    run through the constant-coefficient path that the ROSS comparison (1e-10)
//    validated.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "numerics/model/analysis.hpp"
#include "numerics/model/coefficient_table.hpp"
#include "numerics/model/fem.hpp"
#include "rt/core/error.hpp"

namespace amb::model {
namespace {

double rel(double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); }

TEST(CoefficientTable, LinearAndPchipMatchTheHandValues) {
  CoefficientTable t{{0.0, 1.0, 2.0}, {{0.0, 1.0, 4.0}}, Interpolation::kLinear, false};
  EXPECT_DOUBLE_EQ(t.at(0, 0.5), 0.5);
  EXPECT_DOUBLE_EQ(t.at(0, 1.5), 2.5);
  EXPECT_DOUBLE_EQ(t.at(0, -1.0), 0.0);  // held at the ends, not extrapolated
  EXPECT_DOUBLE_EQ(t.at(0, 3.0), 4.0);
  t.interpolation = Interpolation::kPchip;
  EXPECT_NEAR(t.at(0, 0.5), 0.3125, 1e-15);
  EXPECT_NEAR(t.at(0, 1.5), 2.1875, 1e-15);
  EXPECT_DOUBLE_EQ(t.at(0, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(t.at(0, 3.0), 4.0);
}

TEST(CoefficientTable, PchipIsMonotoneWhereTheDataAre) {
  // A step-like table: a cubic spline would overshoot; PCHIP stays within
  // [min, max] of each interval and monotone.
  CoefficientTable t{{0, 1, 2, 3, 4}, {{1.0, 1.0, 1.0, 5.0, 5.0}}, Interpolation::kPchip, false};
  double prev = t.at(0, 0.0);
  for (int k = 1; k <= 400; ++k) {
    const double v = t.at(0, 4.0 * k / 400);
    EXPECT_GE(v, prev - 1e-15);
    EXPECT_GE(v, 1.0 - 1e-15);
    EXPECT_LE(v, 5.0 + 1e-15);
    prev = v;
  }
}

std::string field_of(const CoefficientTable& t) {
  try {
    validate(t, "/bearings/0", "frequency", {"kxx"});
  } catch (const ConfigError& e) {
    return e.field();
  }
  return "(no error)";
}

TEST(CoefficientTable, BadTablesAreNamed) {
  EXPECT_EQ(field_of({{0, 10, 20}, {{1, 2, 3}}, Interpolation::kLinear, false}), "(no error)");
  EXPECT_EQ(field_of({{0, 20, 10}, {{1, 2, 3}}, Interpolation::kLinear, true}), "/bearings/0/frequency_rpm/2");
  EXPECT_EQ(field_of({{0, 10, 10}, {{1, 2, 3}}, Interpolation::kLinear, false}), "/bearings/0/frequency_rad_s/2");
  EXPECT_EQ(field_of({{10}, {{1}}, Interpolation::kLinear, false}), "/bearings/0/frequency_rad_s");
  EXPECT_EQ(field_of({{-1, 10}, {{1, 2}}, Interpolation::kLinear, false}), "/bearings/0/frequency_rad_s/0");
  EXPECT_EQ(field_of({{0, 10, 20}, {{1, 2}}, Interpolation::kLinear, false}), "/bearings/0/kxx");
}

// The must-show rotor: a 1 m x 50 mm steel shaft in 10 elements with a 20 kg
// disk at mid-span, on two bearings whose 8 coefficients are tabulated at 0,
// 6,000 and 12,000 rpm (linear), anisotropic and cross-coupled, stiffening
// and losing damping with speed, as fluid-film bearings do.
constexpr std::array<double, 3> kTableRpm = {0.0, 6000.0, 12000.0};
const std::array<std::array<double, 3>, 8> kTable = {{
    {1.0e7, 2.0e7, 2.5e7},     // kxx
    {0.0, 1.0e6, 3.0e6},       // kxy
    {0.0, -1.0e6, -3.0e6},     // kyx
    {1.2e7, 1.8e7, 3.0e7},     // kyy
    {1.0e3, 8.0e2, 5.0e2},     // cxx
    {0.0, 50.0, 80.0},         // cxy
    {0.0, 50.0, 80.0},         // cyx
    {1.2e3, 9.0e2, 6.0e2},     // cyy
}};

RotorDescription shaft_and_disk() {
  RotorDescription r;
  r.materials.push_back({"steel", 7850.0, 2.1e11, 0.3});
  r.sections.push_back({1.0, 0.05, 0.0, "steel", 10});
  Disk d;
  d.position_m = 0.5;
  d.mass_kg = 20.0;
  d.polar_inertia_kg_m2 = 0.2;
  d.diametral_inertia_kg_m2 = 0.1;
  r.disks.push_back(d);
  r.damping.kind = Damping::Kind::kRayleigh;
  r.damping.beta_s = 1e-5;
  return r;
}

RotorDescription tabulated_rotor() {
  RotorDescription r = shaft_and_disk();
  for (double z : {0.0, 1.0}) {
    LinearBearing b;
    b.position_m = z;
    CoefficientTable t;
    t.given_in_rpm = true;
    for (double rpm : kTableRpm) t.frequency_rad_s.push_back(rpm_to_rad_s(rpm));
    for (const auto& c : kTable) t.columns.emplace_back(c.begin(), c.end());
    b.table = t;
    r.bearings.push_back(b);
  }
  return r;
}

// The hand computation: each coefficient interpolated linearly at `rpm` here,
// into a rotor with constant coefficients.
RotorDescription constant_rotor_at(double rpm) {
  const size_t k = rpm < kTableRpm[1] ? 0 : 1;
  const double t = std::clamp((rpm - kTableRpm[k]) / (kTableRpm[k + 1] - kTableRpm[k]), 0.0, 1.0);
  std::array<double, 8> c{};
  for (size_t i = 0; i < 8; ++i) c[i] = kTable[i][k] + t * (kTable[i][k + 1] - kTable[i][k]);
  RotorDescription r = shaft_and_disk();
  for (double z : {0.0, 1.0}) {
    LinearBearing b;
    b.position_m = z;
    b.kxx = c[0], b.kxy = c[1], b.kyx = c[2], b.kyy = c[3];
    b.cxx = c[4], b.cxy = c[5], b.cyx = c[6], b.cyy = c[7];
    r.bearings.push_back(b);
  }
  return r;
}

// Both paths do the same arithmetic on matrices that differ by rounding
// (K(b) + (k(w) - k(0)) against k(w) directly); the modes compared are well
// separated, so their frequencies move by ~1e-15 relative: 1e-9 (the issue's
// figure) leaves six orders of margin and still catches a coefficient read at
// the wrong speed (a 1 rpm error moves the first mode by ~5e-6).
TEST(TabulatedBearings, NaturalFrequenciesAtSpeedEqualTheHandInterpolatedRotor) {
  const FemModel tab = assemble(tabulated_rotor());
  ASSERT_TRUE(tab.frequency_dependent());
  for (double rpm : {0.0, 5000.0, 10000.0}) {
    SCOPED_TRACE("rpm " + std::to_string(rpm));
    const FemModel ref = assemble(constant_rotor_at(rpm));
    ASSERT_FALSE(ref.frequency_dependent());
    const double w = rpm_to_rad_s(rpm);
    // The lowest 8 resonant modes (the Rayleigh term overdamps the highest
    // ones, which sort first with no damped frequency).
    const auto resonant = [w](const FemModel& m) {
      std::vector<DampedMode> r;
      for (auto& d : damped_modes(m, Boundary::kSupported, w))
        if (is_resonant(d) && r.size() < 8) r.push_back(d);
      return r;
    };
    const auto a = resonant(tab), b = resonant(ref);
    ASSERT_EQ(a.size(), 8u);
    ASSERT_EQ(b.size(), 8u);
    for (size_t j = 0; j < a.size(); ++j) {
      EXPECT_LT(rel(a[j].damped_freq_hz, b[j].damped_freq_hz), 1e-9) << j;
      EXPECT_LT(rel(a[j].natural_freq_hz, b[j].natural_freq_hz), 1e-9) << j;
      EXPECT_LT(std::abs(a[j].zeta - b[j].zeta), 1e-9) << j;
    }
    const auto pa = planar_modes(tab, Boundary::kSupported, w), pb = planar_modes(ref, Boundary::kSupported);
    for (Eigen::Index j = 0; j < 8; ++j) EXPECT_LT(rel(pa.omega_rad_s(j), pb.omega_rad_s(j)), 1e-9) << j;
  }
  // The coefficients do vary: the first mode at 10,000 rpm is not the one at standstill's coefficients.
  const auto at0 = damped_modes(assemble(constant_rotor_at(0.0)), Boundary::kSupported, rpm_to_rad_s(10000.0), 1);
  const auto at10k = damped_modes(tab, Boundary::kSupported, rpm_to_rad_s(10000.0), 1);
  EXPECT_GT(rel(at10k[0].damped_freq_hz, at0[0].damped_freq_hz), 1e-3);
}

// Campbell on the tabulated rotor (rotor-speed evaluation, the complete basis)
// at 5,000 and 10,000 rpm: every branch point is a mode of the hand-interpolated
// rotor at that speed, to 1e-9 (the 0 rpm point is taken a hair above zero by
// design, track_campbell, so it is compared above instead).
TEST(TabulatedBearings, CampbellReadsTheTablesAtTheRotorSpeed) {
  const FemModel tab = assemble(tabulated_rotor());
  const std::vector<double> speeds = {0.0, 5000.0, 10000.0};
  const auto c = campbell(tab, Boundary::kSupported, speeds, 6, 0);
  for (size_t s = 1; s < speeds.size(); ++s) {
    const auto ref = damped_modes(assemble(constant_rotor_at(speeds[s])), Boundary::kSupported, rpm_to_rad_s(speeds[s]));
    for (size_t k = 0; k < c.branches.size(); ++k) {
      const double f = c.branches[k].freq_hz[s];
      double best = 1.0;
      for (const auto& d : ref) best = std::min(best, rel(f, d.damped_freq_hz));
      EXPECT_LT(best, 1e-9) << "speed " << speeds[s] << " branch " << k;
      EXPECT_EQ(c.branches[k].coefficient_iterations[s], 0);
    }
  }
}

// The fixed point per mode: the converged frequency w satisfies that the
// mode computed with the coefficients read at w has frequency w. Checked on
// the hand-interpolated constant rotor at w, within 2 x tolerance (the
// iterate stops one step short: |w_k - w_k-1| <= tol w, and the mode's
// frequency moves less than w does, |dw_mode/dw_coeff| < 1 here).
TEST(TabulatedBearings, ModeFrequencyFixedPointIsSelfConsistent) {
  const FemModel tab = assemble(tabulated_rotor());
  const double omega = rpm_to_rad_s(5000.0);
  CoefficientEvaluation e;
  e.at = CoefficientEvaluation::At::kModeFrequency;
  e.tolerance = 1e-10;
  e.max_iterations = 100;
  const auto fixed = damped_modes(tab, Boundary::kSupported, omega, 4, e);
  const auto at_speed = damped_modes(tab, Boundary::kSupported, omega, 4);
  ASSERT_EQ(fixed.size(), 4u);
  bool moved = false;
  for (size_t j = 0; j < fixed.size(); ++j) {
    const auto& d = fixed[j];
    ASSERT_TRUE(d.coefficients_converged) << j;
    EXPECT_GT(d.coefficient_iterations, 1) << j;
    const double w = 2 * kPi * d.damped_freq_hz;
    EXPECT_LE(std::abs(d.coefficient_frequency_rad_s - w), e.tolerance * w) << j;
    const auto ref = damped_modes(assemble(constant_rotor_at(rad_s_to_rpm(w))), Boundary::kSupported, omega);
    double best = 1.0;
    for (const auto& r : ref) best = std::min(best, rel(2 * kPi * r.damped_freq_hz, w));
    EXPECT_LT(best, 2 * e.tolerance) << j;
    moved = moved || rel(d.damped_freq_hz, at_speed[j].damped_freq_hz) > 1e-4;
  }
  EXPECT_TRUE(moved) << "reading the tables at the mode frequency changed nothing";
}

TEST(TabulatedBearings, CampbellFixedPointReportsIterationsAndLimits) {
  const FemModel tab = assemble(tabulated_rotor());
  CoefficientEvaluation e;
  e.at = CoefficientEvaluation::At::kModeFrequency;
  const auto c = campbell(tab, Boundary::kSupported, {0.0, 5000.0, 10000.0}, 4, 12, e);
  for (const auto& br : c.branches)
    for (size_t s = 0; s < br.freq_hz.size(); ++s) {
      EXPECT_TRUE(br.coefficients_converged[s]);
      EXPECT_GE(br.coefficient_iterations[s], 1);
    }
  e.max_iterations = 1;  // one step cannot meet 1e-10 when the tables vary
  const auto one = campbell(tab, Boundary::kSupported, {0.0, 5000.0}, 4, 12, e);
  EXPECT_FALSE(one.branches[0].coefficients_converged[1]);
  e.tolerance = 0.0;
  EXPECT_THROW(campbell(tab, Boundary::kSupported, {0.0}, 1, 12, e), ConfigError);
}

TEST(TabulatedBearings, ConstantTablesGiveTheConstantRotorExactly) {
  // Without tables K(b, w) is K(b) itself; a model's answers do not change.
  const FemModel ref = assemble(constant_rotor_at(5000.0));
  EXPECT_EQ((ref.K(Boundary::kSupported, 123.0) - ref.K(Boundary::kSupported)).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((ref.C(Boundary::kSupported, 123.0) - ref.C(Boundary::kSupported)).cwiseAbs().maxCoeff(), 0.0);
}

}  // namespace
}  // namespace amb::model
