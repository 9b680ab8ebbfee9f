// Static analysis (numerics/model/statics.hpp) against closed forms: a simply
// supported beam's sag, the reactions of a statically determinate rotor, and
// the magnet law at the AMB operating point.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "numerics/model/amb.hpp"
#include "numerics/model/fem.hpp"
#include "numerics/model/presets.hpp"
#include "numerics/model/statics.hpp"
#include "rt/core/error.hpp"
#include "rt/core/units.hpp"

namespace amb::model {
namespace {

constexpr double kG = 9.80665;
double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

struct Beam {
  double L = 1.0, d = 0.02, E = 2.1e11, rho = 7850.0, nu = 0.3, kb = 1e10;
  RotorDescription rotor(bool shear) const {
    RotorDescription r;
    r.materials.push_back({"steel", rho, E, nu});
    r.sections.push_back({L, d, 0.0, "steel", 40});
    LinearBearing b;
    b.kxx = b.kyy = kb;
    r.bearings.push_back(b);
    b.position_m = L;
    r.bearings.push_back(b);
    r.shear_deformation = shear;
    return r;
  }
  double w() const { return rho * kPi / 4 * d * d * kG; }  // N/m
  double EI() const { return E * kPi / 64 * d * d * d * d; }
};

// Mid-span sag of a simply supported uniform beam under its own weight,
// 40 elements: Euler-Bernoulli 5 w L^4 / (384 E I), Timoshenko plus the
// shear term w L^2 / (8 kappa G A) (kappa of the solid circle, 6(1+nu)/(7+6nu)),
// both plus the supports' own give (w L/2)/k_b (1e10 N/m: 8e-8 of the sag,
// added rather than neglected). The elements' shape functions solve the
// static beam equations exactly and gravity enters as the consistent load,
// so the nodal sag is exact up to the solve's rounding (K's condition ~1e10
// x eps ~ 1e-6 at worst; measured 3e-11 and 3e-12): 1e-6 is the bound.
TEST(StaticDeflection, SimplySupportedBeamSagsAsTheClosedForm) {
  const Beam bm;
  for (bool shear : {false, true}) {
    const RotorDescription r = bm.rotor(shear);
    const FemModel m = assemble(r);
    const StaticResult s = static_deflection(r, m, {});
    double expected = 5 * bm.w() * std::pow(bm.L, 4) / (384 * bm.EI()) + bm.w() * bm.L / 2 / bm.kb;
    if (shear) {
      const double kappa = 6 * (1 + bm.nu) / (7 + 6 * bm.nu), G = bm.E / (2 * (1 + bm.nu));
      expected += bm.w() * bm.L * bm.L / (8 * kappa * G * kPi / 4 * bm.d * bm.d);
    }
    const double sag = -s.q(m.dof_y(m.node_at(0.5)));
    EXPECT_LT(rel(sag, expected), 1e-6) << "shear " << shear << ": " << sag << " vs " << expected;
    EXPECT_NEAR(s.q(m.dof_x(m.node_at(0.5))), 0.0, 1e-18);  // gravity along -y only
    EXPECT_LT(rel(-s.weight_y_n, bm.w() * bm.L), 1e-12);
  }
}

// The magnet force law written out here (a copy independent of amb.cpp), in
// complex arithmetic for complex-step derivatives: df/dx = Im f(x + i h)/h
// exactly to rounding for h = 1e-30 (no subtraction).
template <class T>
T law(double k, double i0, double g0, T x, T i) {
  const T a = (i0 + i) / (g0 - x), b = (i0 - i) / (g0 + x);
  return k * (a * a - b * b);
}

// The rotor's weight and centre of mass by hand from the description: shaft,
// sleeves (tubes over the shaft), disk and coupling hub.
std::pair<double, double> weight_and_centre(const RotorDescription& r) {
  const double rho = r.materials[0].density_kg_m3;
  double m = 0, mz = 0;
  auto add = [&](double mass, double z) {
    m += mass;
    mz += mass * z;
  };
  const auto& s = r.sections[0];
  add(rho * kPi / 4 * s.outer_diameter_m * s.outer_diameter_m * s.length_m, s.length_m / 2);
  for (const auto& sl : r.sleeves)
    add(rho * kPi / 4 * (sl.outer_diameter_m * sl.outer_diameter_m - sl.inner_diameter_m * sl.inner_diameter_m) *
            sl.length_m,
        sl.start_m + sl.length_m / 2);
  for (const auto& d : r.disks) add(*d.mass_kg, d.position_m);
  for (const auto& p : r.point_masses) add(p.mass_kg, p.position_m);
  return {m * kG, mz / m};
}

// The paper rig levitated (the AMBs hold the rotor centred in the magnets,
// the biased point), without its coupling: two supports, statically
// determinate, so each AMB carries the moment-balance share of the weight,
// R1 = W (z2 - zc)/(z2 - z1), whatever the shaft's flexibility; W and zc by
// hand. Then at that point (x = 0) the static current is R / ki exactly
// (f(0, i) = 4 k i0 i / g0^2 = ki i is linear in i), and the linearised kx is
// the law's derivative there, 4 k (i0^2 + i^2)/g0^3 (complex step on the
// copy above). 1e-9 each: a few solves and sums of ~1e2 terms, rounding
// ~1e-13; the reactions come from an LU of the bordered stiffness (condition
// ~1e10): measured 5e-13 and 5e-12.
TEST(AmbOperatingPoint, StaticCurrentsAreTheWeightEachAmbCarriesOverKi) {
  RotorDescription r = paper_rig();
  r.coupling.reset();
  const FemModel m = assemble(r);
  StaticOptions o;
  o.boundary = Boundary::kAmbLevitated;
  const StaticResult s = static_deflection(r, m, o);
  const auto [W, zc] = weight_and_centre(r);
  const double z1 = r.ambs[0].actuator_position_m, z2 = r.ambs[1].actuator_position_m;
  const double R1 = W * (z2 - zc) / (z2 - z1), R2 = W - R1;
  ASSERT_EQ(s.ambs.size(), 2u);
  EXPECT_LT(rel(s.ambs[0].y.force_n, R1), 1e-9);
  EXPECT_LT(rel(s.ambs[1].y.force_n, R2), 1e-9);
  EXPECT_NEAR(s.ambs[0].x.force_n, 0.0, 1e-12);
  const AmbLinearisation lin0 = linearise(*r.ambs[0].magnet);
  const double k = kMu0 * 150.0 * 150.0 * 1.2e-4 * std::cos(22.5 * kPi / 180) / 4, g0 = 0.4e-3, i0 = 1.0;
  const double ki_bias = 4 * k * i0 / (g0 * g0);
  EXPECT_LT(rel(lin0.ki_n_a, ki_bias), 1e-12);
  for (size_t a = 0; a < 2; ++a) {
    const AmbAxisPoint& p = s.ambs[a].y;
    EXPECT_TRUE(s.ambs[a].magnet_law);
    EXPECT_NEAR(p.displacement_m, 0.0, 1e-18);
    EXPECT_LT(rel(p.current_a, (a == 0 ? R1 : R2) / ki_bias), 1e-9) << a;
    using C = std::complex<double>;
    const double h = 1e-30;
    const double dfdx = law<C>(k, i0, g0, C(0.0, h), C(p.current_a)).imag() / h;
    const double dfdi = law<C>(k, i0, g0, C(0.0), C(p.current_a, h)).imag() / h;
    EXPECT_LT(rel(p.kx_n_m, dfdx), 1e-9) << a;
    EXPECT_LT(rel(p.ki_n_a, dfdi), 1e-9) << a;
    EXPECT_LT(rel(p.kx_n_m, 4 * k * (i0 * i0 + p.current_a * p.current_a) / (g0 * g0 * g0)), 1e-9) << a;
  }
}

// The paper rig as it is (coupling on) and held at the sensors (what the PID's
// integral zeroes): the actuator planes then sit off centre (the shaft sags
// between sensor and magnet), and the static current solves the nonlinear
// law f(x, i) = f there: the law evaluated back gives the AMB force to 1e-9,
// kx and ki are its complex-step derivatives there to 1e-9, and the forces of
// the AMBs and the coupling spring balance the weight to 1e-9.
TEST(AmbOperatingPoint, HeldAtTheSensorsTheCurrentSolvesTheMagnetLawOffCentre) {
  const RotorDescription r = paper_rig();
  const FemModel m = assemble(r);
  StaticOptions o;
  o.boundary = Boundary::kAmbLevitated;
  o.setpoint = AmbSetpoint::kSensor;
  const StaticResult s = static_deflection(r, m, o);
  const AmbLinearisation lin = linearise(*r.ambs[0].magnet);
  double sum = 0;
  for (size_t a = 0; a < 2; ++a) {
    const AmbAxisPoint& p = s.ambs[a].y;
    EXPECT_GT(std::abs(p.displacement_m), 1e-9) << a;  // really off centre
    EXPECT_NEAR(s.q(m.dof_y(m.amb_sensor_nodes[a])), 0.0, 1e-15);
    EXPECT_LT(rel(magnet_force(lin, p.displacement_m, p.current_a), p.force_n), 1e-9) << a;
    using C = std::complex<double>;
    const double h = 1e-30, k = lin.k_force_n_m2_a2;
    const C x(p.displacement_m), i(p.current_a);
    EXPECT_LT(rel(p.kx_n_m, law<C>(k, 1.0, 0.4e-3, x + C(0, h), i).imag() / h), 1e-9) << a;
    EXPECT_LT(rel(p.ki_n_a, law<C>(k, 1.0, 0.4e-3, x, i + C(0, h)).imag() / h), 1e-9) << a;
    sum += p.force_n;
  }
  const double coupling = -r.coupling->k_translational_n_m * s.q(m.dof_y(m.coupling_node));
  EXPECT_LT(rel(sum + coupling, -s.weight_y_n), 1e-9);
}

TEST(StaticDeflection, BadInputIsNamed) {
  const RotorDescription r = Beam{}.rotor(true);
  const FemModel m = assemble(r);
  auto field = [&](const StaticOptions& o) {
    try {
      (void)static_deflection(r, m, o);
    } catch (const ConfigError& e) {
      return e.field();
    }
    return std::string("(no error)");
  };
  StaticOptions o;
  o.boundary = Boundary::kFreeFree;
  EXPECT_EQ(field(o), "/boundary");
  o = {};
  o.loads = {{0.5, 1.0, 0.0}, {1.5, 1.0, 0.0}};
  EXPECT_EQ(field(o), "/loads/1/position_m");
  o = {};
  o.boundary = Boundary::kAmbLevitated;
  EXPECT_EQ(field(o), "/boundary");  // no AMB
}

}  // namespace
}  // namespace amb::model
