// Independent reference tests of the rotordynamic analyses
// (numerics/model/analysis.hpp) against closed-form results.
//
// Analytic sources:
//  - Disk at mid-span of a massless simply supported shaft: translational
//    stiffness 48 EI/L^3 (central point load) and tilt stiffness 12 EI/L
//    (central moment; by antisymmetry each half is a simply supported span
//    L/2 with end moment M0/2, end slope (M0/2)(L/2)/(3EI) = M0 L/(12 EI)).
//    Gyroscopic tilt whirl of a spinning disk (Euler's equations, small
//    tilts): Id w^2 -+ Omega Ip w - kr = 0, i.e.
//      w_f,b = (+-Omega Ip + sqrt(Omega^2 Ip^2 + 4 Id kr)) / (2 Id);
//    the backward branch meets the 1x line at Omega = sqrt(kr/(Id + Ip)).
//    Lalanne & Ferraris, "Rotordynamics Prediction in Engineering" (1998),
//    ch. 2; Friswell et al., "Dynamics of Rotating Machines" (2010), sec. 3.
//  - Jeffcott (Laval) rotor with viscous damping: X = m e W^2 /
//    (k - m W^2 + i c W), peak of the unbalance response at
//    W = wn / sqrt(1 - 2 zeta^2), amplitude m e/(m 2 zeta sqrt(1 - zeta^2)),
//    half-power points from the quadratic below; AF ~ 1/(2 zeta).
//    Vance, Zeidan & Murphy, "Machinery Vibration and Rotordynamics" (2010),
//    ch. 2; API 684 (2005) sec. 2.8 and API 617 (7th ed.) 2.6.2.10 for AF and
//    the separation margins.
//  - Rayleigh's quotient for the small shaft-mass corrections used to size the
//    tolerances: a simply supported beam carrying a central mass adds 17/35 of
//    its mass (Rayleigh, "Theory of Sound", 1877, sec. 182); for the tilt mode
//    the static shape w = theta z (L^2 - 4 z^2)/(2 L^2) adds rho A L^3/210 to
//    Id (integral evaluated by hand).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <string>
#include <vector>

#include "rt/core/error.hpp"
#include "numerics/model/analysis.hpp"
#include "numerics/model/fem.hpp"

namespace amb::model {
namespace {

constexpr double kRadToRpm = rad_s_to_rpm(1.0);  // rpm per rad/s, for the checks below

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

// A rigid disk (explicit m, Ip, Id) at mid-span of a 20 mm x 0.5 m shaft on
// two end bearings kb. The shaft density is scaled by `density_factor` so the
// shaft is nearly massless; its flexibility (EB, shear off) is exact for
// nodal loads, and the bearing compliance is included in the closed form:
//   1/kt = L^3/(48 EI) + 1/(2 kb)      (each bearing carries F/2)
//   1/kr = L/(12 EI) + 2/(L^2 kb)      (reactions +-M0/L rotate the shaft
//                                        rigidly by 2 M0/(L^2 kb)).
struct DiskRotor {
  static constexpr double L = 0.5, d = 0.02, E = 2.1e11, m = 10.0, Ip = 0.08, Id = 0.045;
  double EI = 0, kb = 0, kt = 0, kr = 0, shaft_mass = 0;
  RotorDescription r;

  DiskRotor(double density_factor, double damper_c = 0.0) {
    EI = E * kPi * std::pow(d, 4) / 64.0;
    kb = 100.0 * 48.0 * EI / std::pow(L, 3);
    kt = 1.0 / (std::pow(L, 3) / (48.0 * EI) + 1.0 / (2.0 * kb));
    kr = 1.0 / (L / (12.0 * EI) + 2.0 / (L * L * kb));
    shaft_mass = 7850.0 * density_factor * kPi / 4 * d * d * L;
    r.materials = {Material{"light steel", 7850.0 * density_factor, E, 0.3}};
    r.sections = {ShaftSection{L, d, 0.0, "light steel", 4}};
    r.shear_deformation = false;
    Disk disk;
    disk.position_m = L / 2;
    disk.mass_kg = m;
    disk.polar_inertia_kg_m2 = Ip;
    disk.diametral_inertia_kg_m2 = Id;
    r.disks = {disk};
    LinearBearing b0, b1, damper;
    b0.position_m = 0.0;
    b0.kxx = b0.kyy = kb;
    b1 = b0;
    b1.position_m = L;
    damper.name = "damper at the disk";
    damper.position_m = L / 2;
    damper.cxx = damper.cyy = damper_c;
    r.bearings = {b0, b1};
    if (damper_c > 0) r.bearings.push_back(damper);
  }
  [[nodiscard]] double w_trans() const { return std::sqrt(kt / m); }
  [[nodiscard]] double w_forward(double omega) const {
    return (omega * Ip + std::sqrt(omega * omega * Ip * Ip + 4 * Id * kr)) / (2 * Id);
  }
  [[nodiscard]] double w_backward(double omega) const {
    return (-omega * Ip + std::sqrt(omega * omega * Ip * Ip + 4 * Id * kr)) / (2 * Id);
  }
};

// Tolerance of the gyroscopic tests, 1e-4 relative, from the shaft mass left
// in with density_factor = 1e-3 (m_s = 1.23e-3 kg): by Rayleigh the
// translation sees +17/35 m_s, dw/w = -3.0e-5; the tilt sees
// dId = m_s L^2/210 = 3.3e-5 Id, which moves w_f by at most 0.84 dId/Id =
// 2.7e-5 (at Omega = 1000 rad/s, d ln w_f / d ln Id = -w_f Id /
// sqrt(Omega^2 Ip^2 + 4 Id kr)). The shaft's own rotary inertia rho I L =
// 3e-8 kg m^2 is 7e-7 Id. Bearing compliance is in the closed form.
constexpr double kGyroDensity = 1e-3;
constexpr double kGyroTol = 1e-4;

const DampedMode* nearest(const std::vector<DampedMode>& modes, double w_rad_s) {
  const DampedMode* best = nullptr;
  for (const auto& md : modes)
    if (!best || std::abs(md.damped_freq_hz * 2 * kPi - w_rad_s) <
                     std::abs(best->damped_freq_hz * 2 * kPi - w_rad_s))
      best = &md;
  return best;
}

// ---------------------------------------------------------------------------
// 3. Disk on a nearly massless shaft: forward/backward whirl.

TEST(GyroscopicDisk, DampedModesTiltWhirlMatchesTheClosedForm) {
  const DiskRotor dr(kGyroDensity);
  const auto model = assemble(dr.r);
  for (double omega : {0.0, 300.0, 1000.0}) {
    const auto modes = damped_modes(model, Boundary::kSupported, omega);
    const auto* f = nearest(modes, dr.w_forward(omega));
    const auto* b = nearest(modes, dr.w_backward(omega));
    ASSERT_TRUE(f && b);
    EXPECT_LT(rel(f->damped_freq_hz * 2 * kPi, dr.w_forward(omega)), kGyroTol)
        << "Omega " << omega << " fem " << f->damped_freq_hz * 2 * kPi << " exact " << dr.w_forward(omega);
    EXPECT_LT(rel(b->damped_freq_hz * 2 * kPi, dr.w_backward(omega)), kGyroTol)
        << "Omega " << omega << " fem " << b->damped_freq_hz * 2 * kPi << " exact " << dr.w_backward(omega);
    EXPECT_NEAR(f->zeta, 0.0, 1e-6);  // undamped
    if (omega > 0) {
      EXPECT_NE(f, b);
      EXPECT_EQ(f->whirl, Whirl::kForward) << "Omega " << omega << ": " << to_string(f->whirl);
      EXPECT_EQ(b->whirl, Whirl::kBackward) << "Omega " << omega << ": " << to_string(b->whirl);
    }
  }
  // Forward rises, backward falls with speed (closed form: w_f(1000) = 2181,
  // w_b(1000) = 403.6, w(0) = 938 rad/s).
  EXPECT_GT(dr.w_forward(1000.0), dr.w_forward(0.0) * 2.0);
  EXPECT_LT(dr.w_backward(1000.0), dr.w_backward(0.0) * 0.5);
}

TEST(GyroscopicDisk, DampedModesTranslationPairIsAtTheClosedFormAtEverySpeed) {
  // Translation: 48 EI/L^3 (with the bearings) over m, independent of speed
  // (mid-span: no tilt, so no gyroscopic moment), once per plane: both
  // members of the pair within the same 1e-4 (Rayleigh shaft-mass shift
  // -3.0e-5; planar_modes on this model gives -3.0e-5).
  const DiskRotor dr(kGyroDensity);
  const auto model = assemble(dr.r);
  for (double omega : {0.0, 300.0, 1000.0}) {
    const auto modes = damped_modes(model, Boundary::kSupported, omega);
    std::vector<double> near_trans;
    for (const auto& md : modes)
      if (rel(md.damped_freq_hz * 2 * kPi, dr.w_trans()) < 0.05) near_trans.push_back(md.damped_freq_hz * 2 * kPi);
    ASSERT_EQ(near_trans.size(), 2u) << "Omega " << omega;
    for (double w : near_trans)
      EXPECT_LT(rel(w, dr.w_trans()), kGyroTol) << "Omega " << omega << ": " << w << " vs " << dr.w_trans();
  }
  // Cross-check with the symmetric (K, M) solver on the same model.
  EXPECT_LT(rel(planar_modes(model, Boundary::kSupported).omega_rad_s(0), dr.w_trans()), kGyroTol);
}

// Checks a Campbell diagram of DiskRotor against the closed form.
void check_campbell(const CampbellResult& res, const DiskRotor& dr, const char* which) {
  SCOPED_TRACE(which);
  const auto& rpm = res.speeds_rpm;
  ASSERT_EQ(res.branches.size(), 4u);
  // Branches 0, 1: the translation pair, flat at w_trans.
  for (size_t k = 0; k < 2; ++k)
    for (size_t s = 0; s < rpm.size(); ++s)
      EXPECT_LT(rel(res.branches[k].freq_hz[s] * 2 * kPi, dr.w_trans()), kGyroTol)
          << "branch " << k << " at " << rpm[s] << " rpm";
  // Branches 2, 3: the tilt pair; the one that rises is forward.
  const auto& b2 = res.branches[2];
  const auto& b3 = res.branches[3];
  const bool two_is_forward = b2.freq_hz.back() > b3.freq_hz.back();
  const auto& fw = two_is_forward ? b2 : b3;
  const auto& bw = two_is_forward ? b3 : b2;
  EXPECT_EQ(fw.whirl, Whirl::kForward) << to_string(fw.whirl);
  EXPECT_EQ(bw.whirl, Whirl::kBackward) << to_string(bw.whirl);
  for (size_t s = 0; s < rpm.size(); ++s) {
    const double omega = rpm_to_rad_s(rpm[s]);
    EXPECT_LT(rel(fw.freq_hz[s] * 2 * kPi, dr.w_forward(omega)), kGyroTol) << rpm[s];
    EXPECT_LT(rel(bw.freq_hz[s] * 2 * kPi, dr.w_backward(omega)), kGyroTol) << rpm[s];
  }
  // Critical speeds (1x crossings): the flat translation pair at
  // w_trans = 251.7 rad/s = 2403 rpm (linear interpolation of a flat line is
  // exact) and the backward tilt at sqrt(kr/(Id+Ip)) = 562.7 rad/s = 5374
  // rpm (interpolation error |g''| dW^2/8 / |g'| ~ 0.05 rpm for the 100 rpm
  // grid, 1e-5 relative). The forward tilt never crosses (Ip > Id).
  ASSERT_EQ(res.critical_speeds.size(), 3u);
  const double n_trans = rad_s_to_rpm(dr.w_trans());
  const double n_back = rad_s_to_rpm(std::sqrt(dr.kr / (dr.Id + dr.Ip)));
  EXPECT_LT(rel(res.critical_speeds[0].speed_rpm, n_trans), kGyroTol);
  EXPECT_LT(rel(res.critical_speeds[1].speed_rpm, n_trans), kGyroTol);
  EXPECT_LT(rel(res.critical_speeds[2].speed_rpm, n_back), kGyroTol);
  EXPECT_EQ(res.critical_speeds[2].whirl, Whirl::kBackward);
  EXPECT_NEAR(res.critical_speeds[2].freq_hz, res.critical_speeds[2].speed_rpm / 60.0, 1e-9);
}

std::vector<double> campbell_speeds() {
  std::vector<double> rpm;
  for (int k = 0; k <= 100; ++k) rpm.push_back(100.0 * k);  // 0 .. 10000 rpm
  return rpm;
}

TEST(GyroscopicDisk, PseudoModalCampbellMatchesTheClosedForm) {
  const DiskRotor dr(kGyroDensity);
  check_campbell(campbell(assemble(dr.r), Boundary::kSupported, campbell_speeds(), 4, /*basis_modes=*/3),
                 dr, "pseudo-modal, 3 modes per plane");
}

TEST(GyroscopicDisk, FullModelCampbellMatchesTheClosedForm) {
  const DiskRotor dr(kGyroDensity);
  check_campbell(campbell(assemble(dr.r), Boundary::kSupported, campbell_speeds(), 4, /*basis_modes=*/0),
                 dr, "full model");
}

TEST(GyroscopicDisk, PseudoModalCampbellAgreesWithTheFullModel) {
  const DiskRotor dr(kGyroDensity);
  const auto model = assemble(dr.r);
  const auto rpm = campbell_speeds();
  const auto full = campbell(model, Boundary::kSupported, rpm, 4, /*basis_modes=*/0);
  const auto pseudo = campbell(model, Boundary::kSupported, rpm, 4, /*basis_modes=*/3);
  ASSERT_EQ(full.branches.size(), 4u);
  ASSERT_EQ(pseudo.branches.size(), 4u);
  // 1e-5: with a (nearly) massless shaft the exact whirl shapes are the
  // static deflection shapes under a central force or moment at every speed,
  // and those are the standstill translation and tilt modes, so the
  // truncation error is only O(shaft mass x (w / w_shaft)^2) << 1e-6; the
  // rest is eigen-solver round-off.
  for (size_t k = 0; k < 4; ++k)
    for (size_t s = 0; s < rpm.size(); ++s)
      EXPECT_LT(rel(pseudo.branches[k].freq_hz[s], full.branches[k].freq_hz[s]), 1e-5)
          << "branch " << k << " at " << rpm[s] << " rpm";
}

TEST(GyroscopicDisk, CampbellRejectsBadSpeedLists) {
  const auto model = assemble(DiskRotor(kGyroDensity).r);
  auto field = [&](const std::vector<double>& rpm, int nb) {
    try {
      (void)campbell(model, Boundary::kSupported, rpm, nb);
    } catch (const ConfigError& e) {
      return e.field();
    }
    return std::string("<no error>");
  };
  EXPECT_EQ(field({}, 2), "/speeds_rpm");
  EXPECT_EQ(field({0.0, 100.0, 100.0}, 2), "/speeds_rpm/2");
  EXPECT_EQ(field({0.0, -5.0}, 2), "/speeds_rpm/1");
  EXPECT_EQ(field({0.0, 100.0}, 0), "/n_branches");
}

// ---------------------------------------------------------------------------
// Numerical robustness of damped_modes on an ordinary fine mesh.

TEST(DampedModesRobustness, UndampedPinnedShaftOfAFewHundredDofHasOnlyItsPhysicalModes) {
  // 10 mm x 1 m steel shaft, 80 EB elements (324 DOF, "a few hundred DOF are
  // the norm" per analysis.hpp), pinned by 1e8 EI/L^3 end springs, not
  // spinning, no damping. A conservative system: every eigenvalue is
  // imaginary, none may have Re > 0; the lowest eight are the first four
  // pinned-pinned modes (n pi)^2/L^2 sqrt(EI/rho A), once per plane, within
  // the same 0.5% as fem_test (planar_modes on this very model is within
  // 3e-6 of them, and the spring effect is < 3.2e-6).
  const double L = 1.0, d = 0.01, E = 2.1e11, rho = 7850.0;
  const double I = kPi * std::pow(d, 4) / 64, A = kPi * d * d / 4, EI = E * I;
  RotorDescription r;
  r.materials = {Material{"steel", rho, E, 0.3}};
  r.sections = {ShaftSection{L, d, 0.0, "steel", 80}};
  r.shear_deformation = false;
  r.rotary_inertia = false;
  LinearBearing b0, b1;
  b0.position_m = 0.0;
  b0.kxx = b0.kyy = 1e8 * EI / std::pow(L, 3);
  b1 = b0;
  b1.position_m = L;
  r.bearings = {b0, b1};
  const auto model = assemble(r);
  const auto modes = damped_modes(model, Boundary::kSupported, 0.0);
  double worst_zeta = 0.0;
  for (const auto& md : modes) worst_zeta = std::min(worst_zeta, md.zeta);
  // zeta = -Re/|lambda|; round-off of a sound solver is ~1e-12 here.
  EXPECT_GT(worst_zeta, -1e-6) << "spurious unstable mode(s) in an undamped passive rotor";
  ASSERT_GE(modes.size(), 8u);
  for (int n = 1; n <= 4; ++n) {
    const double exact = n * n * kPi * kPi / (L * L) * std::sqrt(EI / (rho * A));
    for (int plane = 0; plane < 2; ++plane) {
      const auto& md = modes[static_cast<size_t>(2 * (n - 1) + plane)];
      EXPECT_LT(rel(md.damped_freq_hz * 2 * kPi, exact), 0.005)
          << "mode " << n << " plane " << plane << ": eigenvalue " << md.eigenvalue << ", exact "
          << exact << " rad/s";
    }
  }
}

// ---------------------------------------------------------------------------
// 7. Unbalance response of a Jeffcott rotor.

class Jeffcott : public ::testing::Test {
 protected:
  static constexpr double kZeta = 0.02, kMe = 1e-4, kPhase = 0.3;
  // Shaft density 1e-9 of steel (m_s = 1.2e-9 kg): the Rayleigh mass
  // 17/35 m_s = 6e-10 kg shifts |X| by at most Q x 6e-11 = 1.5e-9 relative,
  // and the disk tilt is not excited (unbalance at mid-span of a symmetric
  // rotor), so gyroscopics drop out. The dense LU of the 20x20 dynamic
  // stiffness has cond ~ 1e4: round-off ~1e-12. Tolerance 1e-6 relative.
  Jeffcott() : dr(1e-9, 0.0) {
    c = 2.0 * kZeta * std::sqrt(dr.kt * dr.m);
    dr = DiskRotor(1e-9, c);
    model = assemble(dr.r);
    node = model.disk_nodes.at(0);
    for (double n = 1200.0; n <= 3600.0 + 1e-9; n += 2.0) rpm.push_back(n);
  }
  [[nodiscard]] std::complex<double> exact(double w) const {
    const std::complex<double> i(0, 1);
    return kMe * w * w * std::exp(i * kPhase) / (dr.kt - dr.m * w * w + i * c * w);
  }
  DiskRotor dr;
  double c = 0;
  FemModel model;
  int node = 0;
  std::vector<double> rpm;
};

TEST_F(Jeffcott, ResponseMatchesTheClosedFormAndIsAForwardCircle) {
  const auto res = unbalance_response(model, Boundary::kSupported, rpm, {Unbalance{node, kMe, kPhase}},
                                      {node});
  ASSERT_EQ(res.response.size(), rpm.size());
  for (size_t s = 0; s < rpm.size(); ++s) {
    const double w = rpm_to_rad_s(rpm[s]);
    const auto& o = res.response[s][0];
    const auto X = exact(w);
    EXPECT_LT(std::abs(o.x - X), 1e-6 * std::abs(X)) << rpm[s];
    // Isotropic rotor, force turning with the spin: Y = -i X (x leads y by
    // 90 degrees), a forward circle of radius |X|.
    EXPECT_LT(std::abs(o.y - std::complex<double>(0, -1) * X), 1e-6 * std::abs(X)) << rpm[s];
    EXPECT_NEAR(o.major_m, std::abs(X), 1e-6 * std::abs(X)) << rpm[s];
    EXPECT_NEAR(o.minor_m, std::abs(X), 1e-6 * std::abs(X)) << rpm[s];
    EXPECT_NEAR(o.forward_m, std::abs(X), 1e-6 * std::abs(X)) << rpm[s];
    EXPECT_LT(o.backward_m, 1e-6 * std::abs(X)) << rpm[s];
  }
}

TEST_F(Jeffcott, DampedModeHasTheDesignDampingRatio) {
  // Same rotor with the 1e-3 shaft (the eigen-solver needs a well-scaled M):
  // lambda = -zeta wn +- i wn sqrt(1 - zeta^2); zeta ~ 1/sqrt(m) moves by
  // 1.5e-5 with the Rayleigh shaft mass. Tolerance 1e-4 relative.
  const DiskRotor d3(kGyroDensity, c);
  const auto modes = damped_modes(assemble(d3.r), Boundary::kSupported, 0.0);
  const double wn = d3.w_trans();
  const auto* md = nearest(modes, wn * std::sqrt(1 - kZeta * kZeta));
  ASSERT_TRUE(md);
  EXPECT_LT(rel(md->zeta, kZeta), 1e-4) << md->zeta;
  EXPECT_LT(rel(md->damped_freq_hz * 2 * kPi, wn * std::sqrt(1 - kZeta * kZeta)), 1e-4);
  EXPECT_LT(rel(md->natural_freq_hz * 2 * kPi, wn), 1e-4);
}

// Half-power points of A(r) = r^2 / sqrt((1-r^2)^2 + (2 zeta r)^2), peak
// A^2 = 1/(4 zeta^2 (1 - zeta^2)) at r^2 = 1/(1 - 2 zeta^2): with s = r^2,
// A(s)^2 = A_peak^2/2 is (1 - P/2) s^2 + P (1 - 2 zeta^2) s - P/2 = 0, P = A_peak^2.
struct HalfPower {
  double r_peak, r1, r2, af;
};
HalfPower half_power(double zeta) {
  const double P = 1.0 / (4 * zeta * zeta * (1 - zeta * zeta));
  const double a = 1 - P / 2, b = P * (1 - 2 * zeta * zeta), c = -P / 2;
  const double disc = std::sqrt(b * b - 4 * a * c);
  const double s1 = (-b + disc) / (2 * a), s2 = (-b - disc) / (2 * a);
  HalfPower h;
  h.r_peak = 1.0 / std::sqrt(1 - 2 * zeta * zeta);
  h.r1 = std::sqrt(std::min(s1, s2));
  h.r2 = std::sqrt(std::max(s1, s2));
  h.af = h.r_peak / (h.r2 - h.r1);
  return h;
}

TEST(HalfPowerReference, MatchesAnIndependentBcEvaluation) {
  // bc -l, zeta = 0.02: s1 = 0.9622860845, s2 = 1.0425267504, AF = 24.95997597.
  const auto h = half_power(0.02);
  EXPECT_NEAR(h.r1 * h.r1, 0.9622860845, 1e-9);
  EXPECT_NEAR(h.r2 * h.r2, 1.0425267504, 1e-9);
  EXPECT_NEAR(h.af, 24.95997597, 1e-7);
}

TEST_F(Jeffcott, PeakAmplificationFactorAndSeparationMargin) {
  const auto res = unbalance_response(model, Boundary::kSupported, rpm, {Unbalance{node, kMe, 0.0}}, {node});
  std::vector<double> amp;
  for (const auto& row : res.response) amp.push_back(row[0].major_m);
  const auto peaks = find_peaks(rpm, amp, 3000.0, 5000.0);
  ASSERT_EQ(peaks.size(), 1u);
  const auto& p = peaks[0];
  const double wn = dr.w_trans();
  const auto hp = half_power(kZeta);
  // Peak location and height. The grid (2 rpm) is 1/48 of the half-power
  // half-width; a parabola through three samples of a smooth peak is off by
  // O(dN (dN/bw)^2) ~ 0.003 rpm in speed and O((dN/bw)^2) ~ 1e-4 in height at
  // worst (the three-point top of the resonance curve): speed 1e-5, height 2e-4.
  EXPECT_LT(rel(p.speed_rpm, wn * hp.r_peak * kRadToRpm), 1e-5) << p.speed_rpm;
  const double a_peak = kMe / dr.m / (2 * kZeta * std::sqrt(1 - kZeta * kZeta));
  EXPECT_LT(rel(p.amplitude_m, a_peak), 2e-4) << p.amplitude_m;
  // Half-power points by linear interpolation between 2 rpm samples of a
  // curve with half-width 48 rpm: error ~ dN^2 |A''| / (8 |A'|) ~ 0.1 rpm;
  // tolerance 0.5 rpm each, 0.5% on AF (bandwidth 96 rpm).
  ASSERT_TRUE(p.n1_rpm && p.n2_rpm && p.amplification_factor);
  EXPECT_NEAR(*p.n1_rpm, wn * hp.r1 * kRadToRpm, 0.5);
  EXPECT_NEAR(*p.n2_rpm, wn * hp.r2 * kRadToRpm, 0.5);
  EXPECT_LT(rel(*p.amplification_factor, hp.af), 5e-3) << *p.amplification_factor;
  // AF ~ 1/(2 zeta) for small zeta: exact 24.96 vs 25, O(zeta^2); 1%.
  EXPECT_LT(rel(*p.amplification_factor, 1.0 / (2 * kZeta)), 0.01);
  // API 617 below the operating range: SM = 100 (Nmin - Nc)/Nmin = 19.9%,
  // required min(16, 17 (1 - 1/(AF - 1.5))) = min(16, 16.28) = 16 -> ok.
  EXPECT_FALSE(p.inside_operating_range);
  EXPECT_NEAR(p.separation_margin_pct, 100.0 * (3000.0 - p.speed_rpm) / 3000.0, 1e-9);
  EXPECT_NEAR(p.required_margin_pct, 16.0, 1e-12);
  EXPECT_TRUE(p.margin_ok);
}

// Analytic (test-side) unbalance response curves for find_peaks.
std::vector<double> jeffcott_curve(const std::vector<double>& rpm, double n_crit, double zeta) {
  std::vector<double> a;
  for (double n : rpm) {
    const double r = n / n_crit;
    a.push_back(r * r / std::sqrt(std::pow(1 - r * r, 2) + std::pow(2 * zeta * r, 2)));
  }
  return a;
}

TEST(FindPeaks, ApiMarginsAboveTheRangeAndForAWellDampedPeak) {
  std::vector<double> rpm;
  for (double n = 500.0; n <= 6000.0 + 1e-9; n += 1.0) rpm.push_back(n);
  const double nc = 2400.0;
  {
    // zeta = 0.1, peak above the operating range [1000, 2000] rpm.
    const auto hp = half_power(0.1);
    const auto peaks = find_peaks(rpm, jeffcott_curve(rpm, nc, 0.1), 1000.0, 2000.0);
    ASSERT_EQ(peaks.size(), 1u);
    const auto& p = peaks[0];
    EXPECT_LT(rel(p.speed_rpm, nc * hp.r_peak), 1e-5);
    ASSERT_TRUE(p.amplification_factor);
    EXPECT_LT(rel(*p.amplification_factor, hp.af), 5e-3);  // 1 rpm grid, 480 rpm bandwidth
    const double af = *p.amplification_factor;
    // API 617 above the range: SM = 100 (Nc - Nmax)/Nmax; required
    // min(26, 10 + 17 (1 - 1/(AF - 1.5))) ~ 22 > SM ~ 21.2 -> not ok.
    EXPECT_NEAR(p.separation_margin_pct, 100.0 * (p.speed_rpm - 2000.0) / 2000.0, 1e-9);
    EXPECT_NEAR(p.required_margin_pct, std::min(26.0, 10.0 + 17.0 * (1.0 - 1.0 / (af - 1.5))), 1e-9);
    EXPECT_EQ(p.margin_ok, p.separation_margin_pct >= p.required_margin_pct);
    EXPECT_FALSE(p.margin_ok);
  }
  {
    // zeta = 0.25: AF = 2.04 (half-power formula) < 2.5, no margin required.
    const auto hp = half_power(0.25);
    ASSERT_LT(hp.af, 2.5);
    const auto peaks = find_peaks(rpm, jeffcott_curve(rpm, nc, 0.25), 3000.0, 4000.0);
    ASSERT_EQ(peaks.size(), 1u);
    ASSERT_TRUE(peaks[0].amplification_factor);
    EXPECT_LT(rel(*peaks[0].amplification_factor, hp.af), 5e-3);
    EXPECT_EQ(peaks[0].required_margin_pct, 0.0);
    EXPECT_TRUE(peaks[0].margin_ok);
  }
  {
    // A sharp peak inside the operating range is never acceptable.
    const auto peaks = find_peaks(rpm, jeffcott_curve(rpm, nc, 0.02), 2000.0, 3000.0);
    ASSERT_EQ(peaks.size(), 1u);
    EXPECT_TRUE(peaks[0].inside_operating_range);
    EXPECT_FALSE(peaks[0].margin_ok);
  }
}

TEST(Orbit, HandCases) {
  const std::complex<double> i(0, 1);
  // x = cos, y = sin: forward circle.
  auto o = orbit(1.0, -i);
  EXPECT_NEAR(o.forward_m, 1.0, 1e-15);
  EXPECT_NEAR(o.backward_m, 0.0, 1e-15);
  EXPECT_NEAR(o.major_m, 1.0, 1e-15);
  EXPECT_NEAR(o.minor_m, 1.0, 1e-15);
  // x = cos, y = -sin: backward circle.
  o = orbit(1.0, i);
  EXPECT_NEAR(o.forward_m, 0.0, 1e-15);
  EXPECT_NEAR(o.backward_m, 1.0, 1e-15);
  // Straight line x = cos: half forward, half backward, minor 0.
  o = orbit(1.0, 0.0);
  EXPECT_NEAR(o.forward_m, 0.5, 1e-15);
  EXPECT_NEAR(o.backward_m, 0.5, 1e-15);
  EXPECT_NEAR(o.major_m, 1.0, 1e-15);
  EXPECT_NEAR(o.minor_m, 0.0, 1e-15);
  // Ellipse x = 2 cos, y = sin (forward): semi-axes 2 and 1 = 1.5 +- 0.5.
  o = orbit(2.0, -i);
  EXPECT_NEAR(o.major_m, 2.0, 1e-15);
  EXPECT_NEAR(o.minor_m, 1.0, 1e-15);
  EXPECT_NEAR(o.forward_m, 1.5, 1e-15);
  // Rotated ellipse (phase shift of both by 0.7 rad and x = 2cos(t+.7), y = sin(t+.7)).
  const auto e = std::exp(i * 0.7);
  o = orbit(2.0 * e, -i * e);
  EXPECT_NEAR(o.major_m, 2.0, 1e-14);
  EXPECT_NEAR(o.minor_m, 1.0, 1e-14);
}

// Critical speeds come only from resonant modes (zeta < 1/sqrt(2), the
// damping below which a second-order receptance or unbalance response has a
// peak). Four constant-frequency modes given by their eigenvalues
// lambda = wn (-zeta + i sqrt(1 - zeta^2)); each flat branch meets the 1x line
// at exactly 60 x its damped frequency (linear interpolation of a flat line is
// exact, so 1e-9 relative):
//  - wn 0.5 Hz, zeta 0.9999 (an overdamped pair, damped frequency 0.007 Hz):
//    not resonant; it used to give a "critical" at ~0.4 rpm;
//  - wn 50 Hz, zeta 0.02: critical at 3000 sqrt(1 - 0.0004) rpm;
//  - wn 80 Hz, zeta 0.75 (just above 1/sqrt(2)): not resonant;
//  - wn 100 Hz, zeta 0.69 (just below): critical at 6000 sqrt(1 - 0.4761) rpm.
TEST(CriticalSpeeds, OnlyResonantModesGiveCriticalSpeeds) {
  struct Pole { double wn_hz, zeta; };
  const std::vector<Pole> poles = {{0.5, 0.9999}, {50.0, 0.02}, {80.0, 0.75}, {100.0, 0.69}};
  auto modes_at = [&](double) {
    std::vector<DampedMode> out;
    for (size_t k = 0; k < poles.size(); ++k) {
      DampedMode d;
      const double wn = 2 * kPi * poles[k].wn_hz, z = poles[k].zeta;
      d.eigenvalue = cdouble(-z * wn, wn * std::sqrt(1 - z * z));
      d.damped_freq_hz = d.eigenvalue.imag() / (2 * kPi);
      d.natural_freq_hz = poles[k].wn_hz;
      d.zeta = z;
      d.whirl = Whirl::kForward;
      d.shape = CVec::Zero(4);
      d.shape(static_cast<Eigen::Index>(k)) = 1.0;  // orthogonal shapes: MAC 0 or 1
      out.push_back(d);
    }
    return out;
  };
  std::vector<double> rpm;
  for (int k = 0; k <= 100; ++k) rpm.push_back(100.0 * k);
  // Four branches asked of two resonant modes: an error naming the field,
  // not two branches that never hold a mode.
  try {
    (void)track_campbell(rpm, 4, modes_at);
    ADD_FAILURE() << "4 branches of 2 resonant modes did not throw";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/n_branches");
  }
  const auto c = track_campbell(rpm, 2, modes_at);
  ASSERT_EQ(c.critical_speeds.size(), 2u);
  EXPECT_LT(rel(c.critical_speeds[0].speed_rpm, 3000.0 * std::sqrt(1 - 0.02 * 0.02)), 1e-9);
  EXPECT_LT(rel(c.critical_speeds[1].speed_rpm, 6000.0 * std::sqrt(1 - 0.69 * 0.69)), 1e-9);
  // Each critical speed carries its mode's shape (the unit vectors above).
  ASSERT_EQ(c.critical_speeds[0].shape.size(), 4);
  EXPECT_EQ(c.critical_speeds[0].shape(1), cdouble(1.0));
  EXPECT_EQ(c.critical_speeds[1].shape(3), cdouble(1.0));
  // Only the two resonant modes are tracked, each over the whole sweep.
  ASSERT_EQ(c.branches.size(), 2u);
  for (const auto& b : c.branches)
    for (double f : b.freq_hz) EXPECT_TRUE(std::isfinite(f));
}

TEST(UnbalanceResponse, BadInputIsNamed) {
  const auto model = assemble(DiskRotor(kGyroDensity).r);
  auto field = [&](const std::vector<double>& rpm, const std::vector<Unbalance>& u,
                   const std::vector<int>& nodes) {
    try {
      (void)unbalance_response(model, Boundary::kSupported, rpm, u, nodes);
    } catch (const ConfigError& e) {
      return e.field();
    }
    return std::string("<no error>");
  };
  EXPECT_EQ(field({100.0, -1.0}, {Unbalance{2, 1e-4, 0}}, {2}), "/speeds_rpm/1");
  EXPECT_EQ(field({100.0}, {Unbalance{2, 1e-4, 0}, Unbalance{model.n_nodes(), 1e-4, 0}}, {2}),
            "/unbalance/1/node");
  EXPECT_EQ(field({100.0}, {Unbalance{2, 1e-4, 0}}, {2, -1}), "/nodes/1");
}

}  // namespace
}  // namespace amb::model

#include "numerics/model/presets.hpp"

namespace amb::model {
namespace {

// The paper rig on a 25 mm mesh (24 elements before the splits at features;
// each stretch between features in elements of at most 25 mm): 0.31 m falls
// in the element [0.300, 0.322].
RotorDescription rig_on_25mm_mesh() {
  RotorDescription r = paper_rig();
  r.sections[0].elements = 24;
  return r;
}

// Unbalance off the nodes through the shape functions (no mesh split): 1e-5
// kg m at 0.31 m on the 25 mm mesh against the same rotor meshed with a node
// at 0.31 m (a monitor plane there: a breakpoint of the mesh, so the
// stretch between the disk at 0.300 m and the sensor at 0.455 m is divided
// anew, 1 + 6 elements instead of 7 of 22 mm), at the three monitor planes, 0..10,000 rpm on
// bearings (Supported). Static loads are exact (the shape functions solve
// the element's static equations): nodal displacements agree to 1e-10
// (measured 3e-12, a solve's rounding on K of condition ~1e8). Dynamically
// they are not: the element's own inertia between the nodes is what a node
// at the load resolves, an error that grows as W^4 below the first mode
// (measured 3e-10 at 1000 rpm, 6e-8 at 3000 rpm) and peaks at 3.9e-6 of the
// plane's largest amplitude at the first resonance (amplified by
// 1/(2 zeta), zeta 0.005). Meshing the two rotors differently costs 1e-6 on
// its own (an unbalance at 0.30 m, a node of both: 9.8e-7). So 1e-5 here;
// the `unbalance` command splits the mesh at the unbalance instead (exact:
// model_commands_test). Snapping to the nearest node (0.30 m, what the
// command did before) misses by more than 1e-3.
TEST(UnbalanceOffNodes, ShapeFunctionsAgreeWithAMeshWithANodeThere) {
  const RotorDescription coarse = rig_on_25mm_mesh();
  RotorDescription split = coarse;
  split.monitor_planes.push_back({"at-unbalance", 0.31});
  const FemModel a = assemble(coarse), b = assemble(split);
  const LoadPoint p = a.load_point(0.31);
  ASSERT_EQ(p.node, -1);  // really between nodes
  EXPECT_NEAR(a.node_z_m[static_cast<size_t>(a.elements[static_cast<size_t>(p.element)].node_left)], 0.300, 1e-12);
  // Static: exact nodal displacements.
  Vec Fa = Vec::Zero(a.n_dof()), Fb = Vec::Zero(b.n_dof());
  a.add_point_force(p, 1.0, 0.0, Fa);
  b.add_point_force(b.load_point(0.31), 1.0, 0.0, Fb);
  const Vec qa = a.K(Boundary::kSupported).lu().solve(Fa), qb = b.K(Boundary::kSupported).lu().solve(Fb);
  for (int n : a.monitor_nodes)
    EXPECT_LT(rel(qa(a.dof_x(n)), qb(b.dof_x(b.node_at(a.node_z_m[static_cast<size_t>(n)])))), 1e-10) << n;
  // Dynamic: the unbalance response.
  std::vector<double> rpm;
  for (int k = 0; k <= 100; ++k) rpm.push_back(100.0 * k);
  const auto ra = unbalance_response(a, Boundary::kSupported, rpm, {Unbalance::at(0.31, 1e-5, 0.3)}, a.monitor_nodes);
  std::vector<int> b_planes(b.monitor_nodes.begin(), b.monitor_nodes.begin() + 3);
  const auto rb = unbalance_response(b, Boundary::kSupported, rpm, {{b.node_at(0.31), 1e-5, 0.3}}, b_planes);
  const auto snapped = unbalance_response(a, Boundary::kSupported, rpm, {{a.node_at(0.30), 1e-5, 0.3}}, a.monitor_nodes);
  for (size_t k = 0; k < 3; ++k) {
    double peak = 0, err = 0, err_snapped = 0;
    for (size_t s = 0; s < rpm.size(); ++s) peak = std::max(peak, rb.response[s][k].major_m);
    for (size_t s = 0; s < rpm.size(); ++s) {
      const auto& x = ra.response[s][k];
      const auto& y = rb.response[s][k];
      err = std::max(err, std::abs(x.x - y.x) + std::abs(x.y - y.y));
      const auto& z = snapped.response[s][k];
      err_snapped = std::max(err_snapped, std::abs(z.x - y.x) + std::abs(z.y - y.y));
    }
    EXPECT_LT(err / peak, 1e-5) << "plane " << k;
    EXPECT_GT(err_snapped / peak, 1e-3) << "plane " << k;
  }
}

// The shape functions themselves: they interpolate (weight 1 on the node's
// displacement at a node, the two ends' weights sum to 1 between nodes, as
// a rigid translation must), and a position off the shaft is named.
TEST(UnbalanceOffNodes, LoadPointsInterpolateAndAreChecked) {
  const FemModel m = assemble(rig_on_25mm_mesh());
  for (double z : {0.31, 0.2, 0.5999}) {
    const LoadPoint p = m.load_point(z);
    if (p.node >= 0) continue;
    EXPECT_NEAR(p.weights(0) + p.weights(2), 1.0, 1e-14) << z;
    // A rigid rotation about z: w = (z_node - z) theta, slopes theta; the load
    // vector's virtual work must be w(z) = 0 for it.
    const auto& el = m.elements[static_cast<size_t>(p.element)];
    const double z1 = m.node_z_m[static_cast<size_t>(el.node_left)], z2 = z1 + el.length_m;
    EXPECT_NEAR(p.weights(0) * (z1 - z) + p.weights(1) + p.weights(2) * (z2 - z) + p.weights(3), 0.0, 1e-14) << z;
  }
  const LoadPoint at = m.load_point(0.300);
  EXPECT_EQ(at.node, m.node_at(0.300));
  try {
    (void)unbalance_force(m, {Unbalance::at(0.7, 1e-5)}, 100.0);
    ADD_FAILURE() << "0.7 m on a 0.6 m shaft did not throw";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/unbalance/0/position_m");
  }
}

}  // namespace
}  // namespace amb::model
