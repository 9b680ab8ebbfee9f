// The CVODE engine: against the ZOH engine (oscillator with every lag, delay
// and sine; the PD-levitated paper rig for small motions) and against a
// static Newton solution of the full FEM with the analytic magnet law for
// large motions (stiffening).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "numerics/model/amb.hpp"
#include "rt/plant/linear_plant.hpp"
#include "rt/plant/nonlinear_plant.hpp"
#include "tests/support/counting_allocator.hpp"
#include "tests/unit/rt/plant/plant_test_support.hpp"

namespace amb::plant {
namespace {

using test_support::DiscretePd;
using test_support::Oscillator;
using test_support::paper_fem;

// With the linear force law, CVODE and the exact ZOH integrate the same ODE:
// amplifier lag, sensor lag, a fractional delay split, a sine and a step.
// CVODE at rtol 1e-10 should agree to ~1e-8 relative; 1e-6 leaves room for
// error accumulation over 3000 ticks with restarts at every split.
TEST(NonlinearPlant, LinearLawMatchesZohEngineWithLagsAndDelay) {
  const Oscillator o;
  PlantOptions opt;
  opt.max_speed_rpm = 0;
  opt.amplifier_bandwidth_hz = 800;
  opt.sensor_bandwidth_hz = 2500;
  opt.input_delay_fraction = 0.4;
  opt.disturbances.push_back({ForceDisturbance::Kind::kSine, 0, Axis::kX, 2.0, 61.0, 0.3, 0.0});
  opt.disturbances.push_back({ForceDisturbance::Kind::kStep, 0, Axis::kX, 5.0, 0, 0, 0.05});
  LinearPlant lin;
  lin.configure(o.system(), opt);
  NonlinearPlant nl;
  nl.configure(o.system(), {}, opt);
  PlantInput in;
  PlantOutput a, b;
  double err = 0, amp = 0;
  for (int k = 0; k < 3000; ++k) {
    in.previous_current_A = in.current_A;
    in.current_A[0] = (k / 300) % 2 == 0 ? 1.0 : -0.5;  // square-wave command
    ASSERT_EQ(lin.step(in), StepStatus::kOk);
    ASSERT_EQ(nl.step(in), StepStatus::kOk);
    lin.output(a);
    nl.output(b);
    err = std::max({err, std::abs(a.sensor_m[0] - b.sensor_m[0]), 1e-3 * std::abs(a.coil_current_A[0] - b.coil_current_A[0])});
    amp = std::max(amp, std::abs(a.sensor_m[0]));
  }
  std::printf("oscillator, linear law: CVODE vs ZOH max diff %.2e (amplitude %.2e)\n", err, amp);
  EXPECT_LT(err, 1e-6 * amp);
}

struct RigRun {
  std::vector<double> y;  // sensor samples
  std::array<double, 4> y_end{}, i_end{};
};

// PD-levitated paper rig, a static force at the disk from t = 0 plus an
// unbalance at speed; returns the sensor history.
template <class Engine>
RigRun run_rig(Engine& p, int ticks, double rpm) {
  DiscretePd pd = DiscretePd::paper_rig();
  PlantInput in;
  in.speed_start_rad_s = in.speed_end_rad_s = rpm_to_rad_s(rpm);
  PlantOutput out;
  RigRun r;
  for (int k = 0; k < ticks; ++k) {
    p.output(out);
    in.current_A = pd.step(out.sensor_m);
    for (double v : out.sensor_m) r.y.push_back(v);
    if (p.step(in) != StepStatus::kOk) break;
  }
  p.output(out);
  r.y_end = out.sensor_m;
  r.i_end = in.current_A;
  return r;
}

// Small motions (a few micrometres, x/g0 ~ 1e-2: the magnet law's quadratic
// terms are ~1e-4 of the linear ones): the two engines, each with its own
// basis (with and without -kx), must agree within 1 %.
TEST(NonlinearPlant, SmallMotionsAgreeWithLinearEngineWithin1Percent) {
  const auto& fem = paper_fem();
  PlantOptions opt;
  opt.max_speed_rpm = 3000;
  opt.speed_resolution_rpm = 1500;
  opt.unbalance = {{fem.disk_nodes[0], 2e-6, 0.0}};
  opt.disturbances.push_back({ForceDisturbance::Kind::kStep, fem.disk_nodes[0], Axis::kY, 0.5, 0, 0, 0.0});
  LinearPlant lin;
  lin.configure(rotor_modal_system(fem, 2000.0, true, false), opt);
  NonlinearPlant nl;
  nl.configure(rotor_modal_system(fem, 2000.0, false), rotor_magnet_laws(model::paper_rig()), opt);
  const auto a = run_rig(lin, 2000, 3000);
  const auto b = run_rig(nl, 2000, 3000);
  ASSERT_EQ(a.y.size(), b.y.size());
  double err = 0, amp = 0;
  for (size_t j = 0; j < a.y.size(); ++j) {
    err = std::max(err, std::abs(a.y[j] - b.y[j]));
    amp = std::max(amp, std::abs(a.y[j]));
  }
  std::printf("paper rig small motion (max %.2e m): nonlinear vs linear max diff %.2e (%.3f %%), CVODE steps %ld\n",
              amp, err, 100 * err / amp, nl.cvode_steps());
  EXPECT_LT(amp, 2e-5);
  EXPECT_LT(err, 0.01 * amp);
}

// Large static load: 10 N at the disk moves the rotor tens of um at the
// bearings (printed). Reference: Newton's method on the FULL FEM
// statics (K_struct + K_support) q = f_ext + sum_c e_c f_c(x_c, i_c) with the
// analytic amb::model::magnet_force and the PD's static law i = -kp y_sensor;
// and the same with the linearised force kx x + ki i. The engine's settled
// displacement is compared with the nonlinear solution (tolerance 1 %: the
// static truncation of the modes above 2 kHz, which the nonlinear engine
// does not correct), and its stiffening ratio y_nl / y_lin with the FEM
// ratio (0.1 %: the truncation largely cancels in the ratio). The linear
// counterpart is the ZOH engine without static correction (same truncation).
TEST(NonlinearPlant, LargeDisplacementsStiffenLikeTheMagnetLaw) {
  const auto& fem = paper_fem();
  const auto laws = rotor_magnet_laws(model::paper_rig());
  const DiscretePd pd0 = DiscretePd::paper_rig();
  const double F = 10.0;
  const int disk = fem.disk_nodes[0];

  auto fem_static = [&](bool nonlinear) {
    const Mat Ks = fem.K_struct + fem.K_support;
    Vec q = Vec::Zero(fem.n_dof());
    for (int it = 0; it < 50; ++it) {
      Vec r = Ks * q;
      r(fem.dof_x(disk)) -= F;
      Mat J = Ks;
      for (int a = 0; a < 2; ++a) {
        const int da = fem.dof_x(fem.amb_actuator_nodes[static_cast<size_t>(a)]);
        const int ds = fem.dof_x(fem.amb_sensor_nodes[static_cast<size_t>(a)]);
        const double x = q(da), i = -pd0.kp * q(ds);
        const auto& m = laws[static_cast<size_t>(2 * a)];
        const double f = nonlinear ? model::magnet_force(m, x, i) : m.kx_n_m * x + m.ki_n_a * i;
        const double h = 1e-9;  // central differences of the analytic law
        const double dfdx = nonlinear ? (model::magnet_force(m, x + h, i) - model::magnet_force(m, x - h, i)) / (2 * h)
                                      : m.kx_n_m;
        const double dfdi = nonlinear ? (model::magnet_force(m, x, i + 1e-6) - model::magnet_force(m, x, i - 1e-6)) / 2e-6
                                      : m.ki_n_a;
        r(da) -= f;
        J(da, da) -= dfdx;
        J(da, ds) -= dfdi * (-pd0.kp);
      }
      const Vec dq = J.partialPivLu().solve(r);
      q -= dq;
      if (dq.norm() < 1e-15) break;
    }
    std::array<double, 2> y{};
    for (int a = 0; a < 2; ++a) y[static_cast<size_t>(a)] = q(fem.dof_x(fem.amb_sensor_nodes[static_cast<size_t>(a)]));
    return y;
  };
  const auto y_fem_nl = fem_static(true), y_fem_lin = fem_static(false);

  PlantOptions opt;
  opt.max_speed_rpm = 0;
  opt.disturbances.push_back({ForceDisturbance::Kind::kStep, disk, Axis::kX, F, 0, 0, 0.0});
  NonlinearPlant nl;
  nl.configure(rotor_modal_system(fem, 2000.0, false), laws, opt);
  LinearPlant lin;
  lin.configure(rotor_modal_system(fem, 2000.0, true, false), opt);
  const auto a = run_rig(nl, 4000, 0);
  const auto b = run_rig(lin, 4000, 0);
  for (size_t s = 0; s < 2; ++s) {
    const double ynl = a.y_end[2 * s], ylin = b.y_end[2 * s];
    std::printf("bearing %zu sensor: nonlinear %.4e m (FEM Newton %.4e), linear %.4e m (FEM %.4e); ratio engine %.4f FEM %.4f\n",
                s, ynl, y_fem_nl[s], ylin, y_fem_lin[s], ynl / ylin, y_fem_nl[s] / y_fem_lin[s]);
    EXPECT_NEAR(ynl, y_fem_nl[s], 0.01 * std::abs(y_fem_nl[s]));
    EXPECT_NEAR(ynl / ylin, y_fem_nl[s] / y_fem_lin[s], 1e-3 * y_fem_nl[s] / y_fem_lin[s]);
  }
  // The stiffening is visible: at bearing A (the larger motion) the deflection
  // exceeds the linear one by > 1 %, ten times the ratio tolerance.
  EXPECT_GT(a.y_end[0] / b.y_end[0] - 1.0, 0.01);
}

TEST(NonlinearPlant, StepAllocationsAreCounted) {
  ASSERT_TRUE(test::counting_allocator_installed());
  const auto& fem = paper_fem();
  PlantOptions opt;
  opt.max_speed_rpm = 0;
  opt.unbalance = {{fem.disk_nodes[0], 2e-6, 0.0}};
  NonlinearPlant nl;
  nl.configure(rotor_modal_system(fem, 2000.0, false), rotor_magnet_laws(model::paper_rig()), opt);
  DiscretePd pd = DiscretePd::paper_rig();
  PlantInput in;
  in.speed_start_rad_s = in.speed_end_rad_s = 200.0;
  PlantOutput out;
  std::uint64_t n = 0;
  {
    test::AllocationCounter c;
    for (int k = 0; k < 500; ++k) {
      nl.output(out);
      in.current_A = pd.step(out.sensor_m);
      const auto before = c.allocations();
      ASSERT_EQ(nl.step(in), StepStatus::kOk);
      if (c.allocations() != before) std::printf("  step %d allocated %llu\n", k, static_cast<unsigned long long>(c.allocations() - before));
    }
    n = c.allocations();
  }
  std::printf("nonlinear engine: %llu allocations in 500 steps\n", static_cast<unsigned long long>(n));
  EXPECT_EQ(n, 0u);
}

}  // namespace
}  // namespace amb::plant
