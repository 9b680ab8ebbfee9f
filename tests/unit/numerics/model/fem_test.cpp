// Independent reference tests of the finite-element rotor model
// (numerics/model/rotor.hpp, numerics/model/fem.hpp) against closed-form beam theory.
//
// Every expected number below comes from an analytic formula or a textbook
// value, never from the code under test:
//  - Euler-Bernoulli free-free and pinned-pinned beams: Blevins, "Formulas for
//    Natural Frequency and Mode Shape" (1979), table 8-1; the free-free roots
//    of cos(bL) cosh(bL) = 1 are re-solved here by Newton from the tabulated
//    values 4.7300408, 7.8532046, 10.9956078, 14.1371655.
//  - Rayleigh beam (rotary inertia only) and Timoshenko beam, simply
//    supported: Timoshenko (1921), Phil. Mag. 41; Han, Benaroya & Wei,
//    J. Sound Vib. 225 (1999) 935, the quadratic frequency equation in w^2.
//  - Shear coefficient of a solid circle kappa = 6(1+nu)/(7+6nu): Cowper,
//    J. Appl. Mech. 33 (1966) 335 (the m = 0 case of the hollow formula
//    documented in fem.hpp).
//  - Convergence of the cubic Hermite element with consistent mass: the
//    eigenvalue error is O(h^{2(p+1-m)}) = O(h^4) for p = 3, m = 2 (Strang &
//    Fix, "An Analysis of the Finite Element Method", 1973, section 6.3), and
//    the consistent-mass Rayleigh-Ritz frequencies are upper bounds.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <string>
#include <vector>

#include "rt/core/error.hpp"
#include "numerics/model/fem.hpp"
#include "numerics/model/presets.hpp"
#include "numerics/model/rotor.hpp"

namespace amb::model {
namespace {

constexpr double kE = 2.1e11;    // Pa, steel
constexpr double kRho = 7850.0;  // kg/m^3
constexpr double kNu = 0.3;

RotorDescription uniform_shaft(double length, double diameter, int elements, bool shear,
                               bool rotary) {
  RotorDescription r;
  r.name = "uniform";
  r.materials = {Material{"steel", kRho, kE, kNu}};
  ShaftSection s;
  s.length_m = length;
  s.outer_diameter_m = diameter;
  s.material = "steel";
  s.elements = elements;
  r.sections = {s};
  r.shear_deformation = shear;
  r.rotary_inertia = rotary;
  return r;
}

// Pins both ends with a translational spring k in x and y (slopes free: zero
// end moment, i.e. simply supported).
void pin_ends(RotorDescription& r, double k) {
  LinearBearing left;
  left.name = "left";
  left.position_m = 0.0;
  left.kxx = left.kyy = k;
  LinearBearing right = left;
  right.name = "right";
  right.position_m = r.length_m();
  r.bearings = {left, right};
}

double second_moment(double d) { return kPi * std::pow(d, 4) / 64.0; }
double area(double d) { return kPi * d * d / 4.0; }

// Free-free Euler-Bernoulli roots of cos(x) cosh(x) = 1, Newton from the
// tabulated 8-digit values (the tabulated values are only good to ~1e-8,
// which matters for the convergence-order test below).
double free_free_root(int mode /*1-based*/) {
  const double table[] = {4.7300408, 7.8532046, 10.9956078, 14.1371655};
  double x = table[mode - 1];
  for (int it = 0; it < 50; ++it) {
    const double f = std::cos(x) - 1.0 / std::cosh(x);
    const double df = -std::sin(x) + std::sinh(x) / (std::cosh(x) * std::cosh(x));
    const double dx = f / df;
    x -= dx;
    if (std::abs(dx) < 1e-15 * x) break;
  }
  return x;
}

// Euler-Bernoulli: w = (bL)^2 / L^2 sqrt(EI / rho A).
double eb_omega(double beta_l, double length, double d) {
  return beta_l * beta_l / (length * length) * std::sqrt(kE * second_moment(d) / (kRho * area(d)));
}

// Simply supported Timoshenko beam, mode n, k = n pi / L. With W sin(kz),
// Psi cos(kz) in  kGA (w'' - psi') = rho A w_tt,
//                 EI psi'' + kGA (w' - psi) = rho I psi_tt,
// the determinant gives
//   rhoA rhoI w^4 - [rhoA EI k^2 + rhoA kGA + rhoI kGA k^2] w^2 + kGA EI k^4 = 0;
// the lower root is the bending branch. kGA -> inf gives the Rayleigh beam
// w^2 = EI k^4 / (rhoA (1 + (I/A) k^2)).
double timoshenko_ss_omega(int n, double length, double d, double kappa) {
  const double k = n * kPi / length, A = area(d), I = second_moment(d);
  const double G = kE / (2.0 * (1.0 + kNu)), kga = kappa * G * A, ei = kE * I;
  const double a = kRho * A * kRho * I;
  const double b = kRho * A * ei * k * k + kRho * A * kga + kRho * I * kga * k * k;
  const double c = kga * ei * std::pow(k, 4);
  // Lower root, written to avoid cancellation: w^2 = 2c / (b + sqrt(b^2 - 4ac)).
  return std::sqrt(2.0 * c / (b + std::sqrt(b * b - 4.0 * a * c)));
}

double rayleigh_ss_omega(int n, double length, double d) {
  const double k = n * kPi / length, A = area(d), I = second_moment(d);
  return std::sqrt(kE * I * std::pow(k, 4) / (kRho * A * (1.0 + I / A * k * k)));
}

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

// ---------------------------------------------------------------------------
// 1. Slender Euler-Bernoulli beam, 10 mm x 1 m (L/d = 100).

TEST(FemEulerBernoulli, NewtonRootsMatchTheTabulatedFreeFreeValues) {
  // Sanity of the reference itself: the table is given to 8 digits.
  const double table[] = {4.7300408, 7.8532046, 10.9956078, 14.1371655};
  for (int n = 1; n <= 4; ++n) EXPECT_NEAR(free_free_root(n), table[n - 1], 1e-7) << n;
}

TEST(FemEulerBernoulli, FreeFreeFirstFourBendingModesWithinHalfPercent) {
  const double L = 1.0, d = 0.01;
  const auto model = assemble(uniform_shaft(L, d, 40, /*shear=*/false, /*rotary=*/false));
  const auto modes = planar_modes(model, Boundary::kFreeFree);
  const double w1 = eb_omega(free_free_root(1), L, d);
  // Two rigid-body modes per plane (translation and rotation): w = 0 up to
  // round-off sqrt(eps lambda_max) ~ 1e-2 rad/s, vs w1 = 289 rad/s.
  ASSERT_GE(modes.omega_rad_s.size(), 6);
  EXPECT_LT(std::abs(modes.omega_rad_s(0)), 1e-3 * w1);
  EXPECT_LT(std::abs(modes.omega_rad_s(1)), 1e-3 * w1);
  // Tolerance 0.5% (the requirement). With 40 cubic elements
  // beta*h <= 14.14/40 = 0.35 and the O((beta h)^4) discretisation error is
  // ~1e-5 (see the convergence test), far inside it.
  for (int n = 1; n <= 4; ++n) {
    const double expected = eb_omega(free_free_root(n), L, d);
    EXPECT_LT(rel(modes.omega_rad_s(n + 1), expected), 0.005)
        << "mode " << n << ": fem " << modes.omega_rad_s(n + 1) << " exact " << expected;
  }
}

TEST(FemEulerBernoulli, PinnedPinnedFirstFourModesWithinHalfPercent) {
  const double L = 1.0, d = 0.01;
  auto r = uniform_shaft(L, d, 40, false, false);
  // End springs k = 1e8 EI/L^3. First-order perturbation of the pinned mode
  // sin(n pi z/L): the end reactions R = EI (n pi/L)^3 store 2 R^2/(2k) in the
  // springs against the beam's EI (n pi/L)^4 L/4, so
  //   dw/w ~= -2 (n pi)^2 EI / (k L^3) <= 3.2e-6 for n <= 4  << 0.5%.
  const double EI = kE * second_moment(d);
  pin_ends(r, 1e8 * EI / std::pow(L, 3));
  const auto model = assemble(r);
  const auto modes = planar_modes(model, Boundary::kSupported);
  for (int n = 1; n <= 4; ++n) {
    const double expected = eb_omega(n * kPi, L, d);
    EXPECT_LT(rel(modes.omega_rad_s(n - 1), expected), 0.005)
        << "mode " << n << ": fem " << modes.omega_rad_s(n - 1) << " exact " << expected;
  }
}

// ---------------------------------------------------------------------------
// 2. Short thick beam, 200 mm x 1 m (L/d = 5), simply supported.

class ThickBeam : public ::testing::Test {
 protected:
  static constexpr double L = 1.0, d = 0.2;
  static constexpr int kElements = 40;
  static PlanarModes modes(bool shear, bool rotary) {
    auto r = uniform_shaft(L, d, kElements, shear, rotary);
    // Same 1e8 EI/L^3 end springs as above: <= 3.2e-6 frequency error.
    pin_ends(r, 1e8 * kE * second_moment(d) / std::pow(L, 3));
    return planar_modes(assemble(r), Boundary::kSupported);
  }
  // Cowper's solid-circle coefficient, the m = 0 case of fem.hpp's formula.
  static double kappa() { return 6.0 * (1.0 + kNu) / (7.0 + 6.0 * kNu); }
};

TEST_F(ThickBeam, ShearCoefficientOfASolidCircleIsCowpers) {
  // 6 * 1.3 / 8.8 = 0.886363...
  EXPECT_NEAR(shear_coefficient(kNu, d, 0.0), 7.8 / 8.8, 1e-15);
  // Thin-walled tube limit m -> 1: kappa -> 6(1+nu)*4 / (4(7+6nu) + 20+12nu)
  // = 2(1+nu)/(4+3nu) (Cowper 1966, thin-walled tube).
  EXPECT_NEAR(shear_coefficient(kNu, 1.0, 1.0 - 1e-9), 2.0 * 1.3 / (4.0 + 0.9), 1e-8);
}

TEST_F(ThickBeam, TimoshenkoElementMatchesTimoshenkoTheoryFirstFourModes) {
  // The reference formula itself, against an independent evaluation of the
  // same quadratic in bc (20 digits): 2438.67581, 8731.15213, 17156.3287,
  // 26588.8016 rad/s.
  const double bc_values[] = {2438.67581, 8731.15213, 17156.3287, 26588.8016};
  for (int n = 1; n <= 4; ++n)
    EXPECT_NEAR(timoshenko_ss_omega(n, L, d, kappa()), bc_values[n - 1], 1e-3) << n;
  const auto pm = modes(/*shear=*/true, /*rotary=*/true);
  // Tolerance 1% (the requirement). The Timoshenko element with
  // interdependent interpolation (Friswell et al. 5.4) is exact in statics,
  // but its shear strain w' - psi is constant within an element, so the
  // shear energy of a mode with shear strain ~cos(kz) is approximated to a
  // relative O((k h)^2/12): the frequency error is O(h^2), ~ (1/2) x (shear
  // energy fraction, ~0.4 for mode 4 at L/d = 5) x (k h)^2/12 ~ 0.2% for
  // mode 4 with k h = 4 pi/40 = 0.31, 5x inside 1%. Springs add 3e-6. The
  // modes stay below the second (shear) spectrum, which starts at
  // sqrt(kappa G A / rho I) = 6.0e4 rad/s here.
  for (int n = 1; n <= 4; ++n) {
    const double expected = timoshenko_ss_omega(n, L, d, kappa());
    EXPECT_LT(rel(pm.omega_rad_s(n - 1), expected), 0.01)
        << "mode " << n << ": fem " << pm.omega_rad_s(n - 1) << " timoshenko " << expected;
  }
}

TEST_F(ThickBeam, RayleighBeamRotaryInertiaOnlyMatchesTheory) {
  const auto pm = modes(/*shear=*/false, /*rotary=*/true);
  for (int n = 1; n <= 4; ++n) {
    const double expected = rayleigh_ss_omega(n, L, d);
    EXPECT_LT(rel(pm.omega_rad_s(n - 1), expected), 1e-3)
        << "mode " << n << ": fem " << pm.omega_rad_s(n - 1) << " rayleigh " << expected;
  }
}

TEST_F(ThickBeam, EulerBernoulliIsMeasurablyOffForTheThickBeam) {
  const auto pm = modes(/*shear=*/false, /*rotary=*/false);
  for (int n = 1; n <= 3; ++n) {
    const double eb = eb_omega(n * kPi, L, d);
    const double timo = timoshenko_ss_omega(n, L, d, kappa());
    // The FEM EB element reproduces EB theory (0.1%, as above) ...
    EXPECT_LT(rel(pm.omega_rad_s(n - 1), eb), 1e-3) << n;
    // ... and EB theory overestimates the thick beam. Analytic errors at
    // L/d = 5 (the two formulas, evaluated with bc): mode 1 +4.66%, mode 2
    // +16.9%, mode 3 +33.9% (w_timoshenko = 2438.68, 8731.15, 17156.3 rad/s).
    // The classical estimate (1 + (k r)^2 (1 + E/(kappa G)))^(-1/2) with
    // r^2 = d^2/16 gives 4.8% for mode 1, consistent.
    const double analytic_error = eb / timo - 1.0;
    EXPECT_GT(analytic_error, 0.03) << n;
    EXPECT_GT(pm.omega_rad_s(n - 1) / timo - 1.0, 0.03) << n;
    // The FEM EB-vs-Timoshenko-theory gap equals the analytic gap to 0.1%.
    EXPECT_NEAR(pm.omega_rad_s(n - 1) / timo - 1.0, analytic_error, 1e-3 * (1 + analytic_error))
        << n;
  }
}

TEST_F(ThickBeam, TimoshenkoElementConvergesToTimoshenkoTheory) {
  // The FEM Timoshenko frequencies approach the continuum theory as the mesh
  // is refined: monotone, and at least second order (constant shear strain
  // per element, see above), so the 1% above is discretisation, not a model
  // mismatch (a wrong kappa, G or mass term would leave a floor).
  std::vector<std::vector<double>> err(4);
  for (int ne : {20, 40, 80}) {
    auto r = uniform_shaft(L, d, ne, true, true);
    pin_ends(r, 1e8 * kE * second_moment(d) / std::pow(L, 3));
    const auto pm = planar_modes(assemble(r), Boundary::kSupported);
    for (int n = 1; n <= 4; ++n)
      err[static_cast<size_t>(n - 1)].push_back(rel(pm.omega_rad_s(n - 1), timoshenko_ss_omega(n, L, d, kappa())));
  }
  for (size_t n = 0; n < 4; ++n) {
    EXPECT_LT(err[n][1], err[n][0]) << n + 1;
    EXPECT_LT(err[n][2], err[n][1]) << n + 1;
    EXPECT_GT(std::log2(err[n][1] / err[n][2]), 1.8) << "mode " << n + 1;
    EXPECT_LT(err[n][2], 1e-3) << "mode " << n + 1;  // 80 elements: (k h)^2 four times smaller
  }
}

// ---------------------------------------------------------------------------
// 4. Convergence under refinement (cubic EB element, free-free).

TEST(FemConvergence, FreeFreeErrorFallsMonotonicallyWithOrderFour) {
  const double L = 1.0, d = 0.01;
  const std::vector<int> counts{4, 8, 16, 32};
  std::vector<std::vector<double>> err(3);
  for (int ne : counts) {
    const auto pm = planar_modes(assemble(uniform_shaft(L, d, ne, false, false)), Boundary::kFreeFree);
    for (int n = 1; n <= 3; ++n) {
      const double exact = eb_omega(free_free_root(n), L, d);
      const double fem = pm.omega_rad_s(n + 1);
      // Consistent mass + conforming element = Rayleigh-Ritz: upper bound.
      EXPECT_GT(fem, exact * (1 - 1e-12)) << "mode " << n << " elements " << ne;
      err[static_cast<size_t>(n - 1)].push_back(rel(fem, exact));
    }
  }
  for (size_t n = 0; n < 3; ++n) {
    for (size_t k = 1; k < counts.size(); ++k)
      EXPECT_LT(err[n][k], err[n][k - 1]) << "mode " << n + 1 << " elements " << counts[k];
    // Observed order log2(e(h)/e(h/2)) on the two finest pairs. Asymptotically
    // 4; the next term is O((beta h)^2) relative, <= (11/16)^2/12 ~ 4% of the
    // error at 16 elements, so [3.7, 4.3] (16->32: [3.8, 4.2]). The smallest
    // error (mode 1, 32 elements) is ~3e-7, far above round-off (~1e-12).
    const double p_8_16 = std::log2(err[n][1] / err[n][2]);
    const double p_16_32 = std::log2(err[n][2] / err[n][3]);
    EXPECT_NEAR(p_8_16, 4.0, 0.3) << "mode " << n + 1;
    EXPECT_NEAR(p_16_32, 4.0, 0.2) << "mode " << n + 1;
  }
}

// ---------------------------------------------------------------------------
// 5. Matrix properties on a rotor with every kind of part.

struct FullRotor {
  RotorDescription r;
  double hand_mass = 0.0;
  FullRotor() {
    r.name = "full";
    r.materials = {Material{"steel", 7850.0, 2.1e11, 0.3}, Material{"lamination", 7600.0, 2.0e11, 0.29}};
    r.sections = {ShaftSection{0.1, 0.03, 0.0, "steel", 3}, ShaftSection{0.3, 0.04, 0.01, "steel", 8},
                  ShaftSection{0.1, 0.03, 0.0, "steel", 3}};
    Sleeve sl;
    sl.name = "amb rotor";
    sl.start_m = 0.12;
    sl.length_m = 0.05;
    sl.outer_diameter_m = 0.06;
    sl.inner_diameter_m = 0.04;
    sl.material = "lamination";
    sl.effective_diameter_m = 0.045;
    r.sleeves = {sl};
    Disk geo;
    geo.name = "geometric";
    geo.position_m = 0.3;
    geo.outer_diameter_m = 0.2;
    geo.inner_diameter_m = 0.04;
    geo.thickness_m = 0.02;
    geo.material = "steel";
    Disk expl;
    expl.name = "explicit";
    expl.position_m = 0.45;
    expl.mass_kg = 1.5;
    expl.polar_inertia_kg_m2 = 0.003;
    expl.diametral_inertia_kg_m2 = 0.0017;
    r.disks = {geo, expl};
    r.point_masses = {PointMass{"nut", 0.05, 0.2}};
    Amb a;
    a.name = "amb";
    a.actuator_position_m = 0.145;
    a.sensor_position_m = 0.18;
    a.kx_n_m = 2.0e5;
    a.ki_n_a = 50.0;
    r.ambs = {a};
    LinearBearing b;
    b.position_m = 0.5;
    b.kxx = b.kyy = 1e7;
    r.bearings = {b};
    // By hand: rho pi/4 (Do^2 - Di^2) L for each part.
    const double q = kPi / 4.0;
    hand_mass = 7850.0 * q * (0.03 * 0.03 * 0.1 * 2 + (0.04 * 0.04 - 0.01 * 0.01) * 0.3)  // shaft
                + 7600.0 * q * (0.06 * 0.06 - 0.04 * 0.04) * 0.05                      // sleeve
                + 7850.0 * q * (0.2 * 0.2 - 0.04 * 0.04) * 0.02                        // disk 1
                + 1.5 + 0.2;                                                           // disk 2, nut
  }
};

double max_abs(const Mat& m) { return m.cwiseAbs().maxCoeff(); }

TEST(FemMatrices, SymmetryDefinitenessAndSkewGyroscopics) {
  for (bool shear : {true, false}) {
    FullRotor f;
    f.r.shear_deformation = shear;
    const auto m = assemble(f.r);
    // Symmetric to 1e-12 relative (assembly of symmetric blocks is exact up
    // to round-off of the sums).
    EXPECT_LE(max_abs(m.M - m.M.transpose()), 1e-12 * max_abs(m.M)) << shear;
    EXPECT_LE(max_abs(m.K_struct - m.K_struct.transpose()), 1e-12 * max_abs(m.K_struct)) << shear;
    // G skew-symmetric and non-trivial.
    EXPECT_GT(max_abs(m.G), 0.0);
    EXPECT_LE(max_abs(m.G + m.G.transpose()), 1e-12 * max_abs(m.G)) << shear;
    // M positive definite.
    Eigen::LLT<Mat> llt(m.M);
    EXPECT_EQ(llt.info(), Eigen::Success) << shear;
    Eigen::SelfAdjointEigenSolver<Mat> em(m.M);
    EXPECT_GT(em.eigenvalues().minCoeff(), 0.0) << shear;

    // K_struct: the four analytic rigid-body vectors are in its null space
    // (x translation, x rotation x = z / slope 1, and the same in y) ...
    const int nd = m.n_dof();
    std::vector<Vec> rigid(4, Vec::Zero(nd));
    for (int k = 0; k < m.n_nodes(); ++k) {
      const double z = m.node_z_m[static_cast<size_t>(k)];
      rigid[0](m.dof_x(k)) = 1.0;
      rigid[1](m.dof_x(k)) = z;
      rigid[1](m.dof_tx(k)) = 1.0;
      rigid[2](m.dof_y(k)) = 1.0;
      rigid[3](m.dof_y(k)) = z;
      rigid[3](m.dof_ty(k)) = 1.0;
    }
    const double knorm = m.K_struct.norm();
    for (const auto& u : rigid) EXPECT_LE((m.K_struct * u).norm(), 1e-12 * knorm * u.norm()) << shear;
    // ... and there are exactly four of them: K phi = lambda M phi has four
    // eigenvalues at round-off level (|lambda| ~ eps lambda_max) and the fifth
    // (the first bending mode, lambda ~ 1e7 here) is many orders above them.
    // PSD: no eigenvalue below round-off.
    Eigen::GeneralizedSelfAdjointEigenSolver<Mat> ek(m.K_struct, m.M);
    const Vec lam = ek.eigenvalues();
    const double lmax = lam.cwiseAbs().maxCoeff();
    EXPECT_GE(lam.minCoeff(), -1e-10 * lmax) << shear;
    for (int j = 0; j < 4; ++j) EXPECT_LE(std::abs(lam(j)), 1e-10 * lmax) << shear << " " << j;
    EXPECT_GT(lam(4), 1e-7 * lmax) << shear;
    EXPECT_GT(lam(4), 1e6 * std::abs(lam(3))) << shear;
  }
}

TEST(FemMatrices, AmbNegativeStiffnessOnlyOnTheActuatorDofs) {
  FullRotor f;
  const auto m = assemble(f.r);
  const int a = m.node_at(0.145);
  ASSERT_EQ(m.amb_actuator_nodes.size(), 1u);
  EXPECT_EQ(m.amb_actuator_nodes[0], a);
  EXPECT_EQ(m.amb_sensor_nodes[0], m.node_at(0.18));
  EXPECT_EQ(m.K_amb(m.dof_x(a), m.dof_x(a)), -2.0e5);
  EXPECT_EQ(m.K_amb(m.dof_y(a), m.dof_y(a)), -2.0e5);
  Mat rest = m.K_amb;
  rest(m.dof_x(a), m.dof_x(a)) = 0.0;
  rest(m.dof_y(a), m.dof_y(a)) = 0.0;
  EXPECT_EQ(max_abs(rest), 0.0);
  // Current input: ki on the actuator x (column 0) and y (column 1) DOFs.
  const Mat B = m.amb_current_input();
  ASSERT_EQ(B.cols(), 2);
  EXPECT_EQ(B(m.dof_x(a), 0), 50.0);
  EXPECT_EQ(B(m.dof_y(a), 1), 50.0);
  EXPECT_EQ(B.cwiseAbs().sum(), 100.0);
  // K(AmbLevitated) = K_struct + K_support + K_amb.
  EXPECT_LE(max_abs(m.K(Boundary::kAmbLevitated) - (m.K_struct + m.K_support + m.K_amb)), 0.0);
}

TEST(FemMatrices, TotalMassIsTheSumOfThePartsAndTheRigidTranslationMass) {
  for (bool shear : {true, false}) {
    FullRotor f;
    f.r.shear_deformation = shear;
    const auto m = assemble(f.r);
    // Hand sum ~ 6.2 kg; both are sums of the same few terms: 1e-12.
    EXPECT_NEAR(m.total_mass_kg, f.hand_mass, 1e-12 * f.hand_mass) << shear;
    Vec ux = Vec::Zero(m.n_dof()), uy = Vec::Zero(m.n_dof());
    for (int k = 0; k < m.n_nodes(); ++k) {
      ux(m.dof_x(k)) = 1.0;
      uy(m.dof_y(k)) = 1.0;
    }
    // The consistent mass integrates a rigid translation exactly:
    // u^T M u = the mass (sum over elements, 1e-12 relative for round-off).
    EXPECT_NEAR(ux.dot(m.M * ux), f.hand_mass, 1e-12 * f.hand_mass) << shear;
    EXPECT_NEAR(uy.dot(m.M * uy), f.hand_mass, 1e-12 * f.hand_mass) << shear;
  }
}

TEST(FemMatrices, MeshHasANodeAtEveryFeature) {
  FullRotor f;
  const auto m = assemble(f.r);
  for (double z : {0.0, 0.05, 0.1, 0.12, 0.145, 0.17, 0.18, 0.3, 0.4, 0.45, 0.5})
    EXPECT_NO_THROW((void)m.node_at(z)) << z;
  EXPECT_EQ(m.disk_nodes[0], m.node_at(0.3));
  EXPECT_EQ(m.disk_nodes[1], m.node_at(0.45));
  // Each section has at least its requested element count (3 + 8 + 3).
  EXPECT_GE(static_cast<int>(m.elements.size()), 14);
  EXPECT_THROW((void)m.node_at(0.4999), ConfigError);
}

// ---------------------------------------------------------------------------
// 8. Bad input: amb::ConfigError naming the exact JSON pointer.

RotorDescription valid_rotor() {
  RotorDescription r = uniform_shaft(0.5, 0.02, 4, true, true);
  r.sections.push_back(ShaftSection{0.2, 0.03, 0.0, "steel", 2});
  Disk dk;
  dk.position_m = 0.25;
  dk.mass_kg = 2.0;
  dk.polar_inertia_kg_m2 = 0.01;
  dk.diametral_inertia_kg_m2 = 0.005;
  r.disks = {dk};
  return r;
}

std::string field_of(const RotorDescription& r) {
  try {
    (void)assemble(r);
  } catch (const ConfigError& e) {
    // validate() must name the same field as assemble().
    try {
      validate(r);
    } catch (const ConfigError& v) {
      if (v.field() != e.field()) return "validate/assemble disagree: " + v.field() + " vs " + e.field();
    }
    return e.field();
  } catch (const std::exception& e) {
    return std::string("not a ConfigError: ") + e.what();
  }
  return "<no error>";
}

TEST(FemBadInput, ValidRotorAssembles) { EXPECT_EQ(field_of(valid_rotor()), "<no error>"); }

TEST(FemBadInput, EachBadFieldIsNamedByItsJsonPointer) {
  struct Case {
    const char* what;
    void (*mutate)(RotorDescription&);
    const char* field;
  };
  const Case cases[] = {
      {"zero length", [](RotorDescription& r) { r.sections[0].length_m = 0.0; }, "/sections/0/length_m"},
      {"negative length", [](RotorDescription& r) { r.sections[1].length_m = -0.1; },
       "/sections/1/length_m"},
      {"NaN length", [](RotorDescription& r) { r.sections[0].length_m = std::nan(""); },
       "/sections/0/length_m"},
      {"zero diameter", [](RotorDescription& r) { r.sections[0].outer_diameter_m = 0.0; },
       "/sections/0/outer_diameter_m"},
      {"negative diameter", [](RotorDescription& r) { r.sections[1].outer_diameter_m = -0.03; },
       "/sections/1/outer_diameter_m"},
      {"inner == outer", [](RotorDescription& r) { r.sections[0].inner_diameter_m = 0.02; },
       "/sections/0/inner_diameter_m"},
      {"inner > outer", [](RotorDescription& r) { r.sections[1].inner_diameter_m = 0.05; },
       "/sections/1/inner_diameter_m"},
      {"negative inner", [](RotorDescription& r) { r.sections[0].inner_diameter_m = -0.001; },
       "/sections/0/inner_diameter_m"},
      {"zero elements", [](RotorDescription& r) { r.sections[0].elements = 0; }, "/sections/0/elements"},
      {"missing material", [](RotorDescription& r) { r.sections[1].material = "unobtainium"; },
       "/sections/1/material"},
      {"no materials", [](RotorDescription& r) { r.materials.clear(); }, "/materials"},
      {"no sections", [](RotorDescription& r) { r.sections.clear(); }, "/sections"},
      {"disk beyond the end", [](RotorDescription& r) { r.disks[0].position_m = 0.71; },
       "/disks/0/position_m"},
      {"disk before the start", [](RotorDescription& r) { r.disks[0].position_m = -0.01; },
       "/disks/0/position_m"},
      {"disk with neither mass nor geometry",
       [](RotorDescription& r) {
         r.disks[0].mass_kg.reset();
         r.disks[0].polar_inertia_kg_m2.reset();
         r.disks[0].diametral_inertia_kg_m2.reset();
       },
       "/disks/0"},
      {"disk zero mass", [](RotorDescription& r) { r.disks[0].mass_kg = 0.0; }, "/disks/0/mass_kg"},
      {"disk geometry, unknown material",
       [](RotorDescription& r) {
         r.disks[0].mass_kg.reset();
         r.disks[0].outer_diameter_m = 0.1;
         r.disks[0].thickness_m = 0.01;
         r.disks[0].material = "unobtainium";
       },
       "/disks/0/material"},
      {"point mass outside",
       [](RotorDescription& r) { r.point_masses = {PointMass{"p", 0.8, 1.0}}; },
       "/point_masses/0/position_m"},
      {"bearing outside",
       [](RotorDescription& r) {
         LinearBearing b;
         b.position_m = 0.7000001;
         r.bearings = {LinearBearing{}, b};
       },
       "/bearings/1/position_m"},
      {"sleeve past the end",
       [](RotorDescription& r) {
         Sleeve s;
         s.start_m = 0.6;
         s.length_m = 0.2;
         s.outer_diameter_m = 0.05;
         s.inner_diameter_m = 0.03;
         s.material = "steel";
         r.sleeves = {s};
       },
       "/sleeves/0/length_m"},
      {"sensor outside",
       [](RotorDescription& r) {
         Amb a;
         a.actuator_position_m = 0.1;
         a.sensor_position_m = 0.9;
         a.kx_n_m = 1e5;
         a.ki_n_a = 10;
         r.ambs = {a};
       },
       "/ambs/0/sensor_position_m"},
      {"amb without gains or magnet",
       [](RotorDescription& r) {
         Amb a;
         a.actuator_position_m = 0.1;
         a.sensor_position_m = 0.1;
         r.ambs = {a};
       },
       "/ambs/0"},
  };
  for (const auto& c : cases) {
    auto r = valid_rotor();
    c.mutate(r);
    EXPECT_EQ(field_of(r), c.field) << c.what;
  }
}

}  // namespace
}  // namespace amb::model

namespace amb::model {
namespace {

// Negative equivalent stiffness and damping are accepted (issue 15): a PD
// softer than kx nets a negative spring. On a rigid translation t (1 on
// every x DOF) the shaft's bending stiffness and damping vanish, so t' K t
// and t' C t at the supported boundary are the supports' own sums: the two
// AMBs' -1e5 N/m and -20 N s/m plus the coupling's 2e4 N/m and 5 N s/m
// (1e-9 relative: sums of ~1e2 terms of size up to ~1e9). The lowest planar
// mode is then unstable (negative signed omega). NaN is still refused.
TEST(NegativeEquivalents, AreAcceptedAndActAsNegativeSprings) {
  RotorDescription r = paper_rig();
  for (auto& a : r.ambs) {
    a.equivalent_stiffness_n_m = -1e5;
    a.equivalent_damping_ns_m = -20.0;
  }
  const FemModel m = assemble(r);
  Vec t = Vec::Zero(m.n_dof());
  for (int n = 0; n < m.n_nodes(); ++n) t(m.dof_x(n)) = 1.0;
  const double ktt = t.dot(m.K(Boundary::kSupported) * t);
  const double ctt = t.dot((m.C(Boundary::kSupported) - m.C_struct) * t);
  EXPECT_LT(std::abs(ktt - (-2e5 + 2e4)) / 1.8e5, 1e-9);
  EXPECT_LT(std::abs(ctt - (-40.0 + 5.0)) / 35.0, 1e-9);
  EXPECT_LT(planar_modes(m, Boundary::kSupported).omega_rad_s(0), 0.0);
  r.ambs[1].equivalent_damping_ns_m = std::nan("");
  try {
    validate(r);
    ADD_FAILURE() << "NaN accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/ambs/1/equivalent_damping_ns_m");
  }
}

}  // namespace
}  // namespace amb::model
