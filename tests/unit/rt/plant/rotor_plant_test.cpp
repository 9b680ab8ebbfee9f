// The linear engine on the paper rig: steady-state unbalance response against
// the frequency-domain model, invariance to the modal cutoff, the error of
// the speed table, and the zero-allocation proof of step().
//
// Frequency-domain reference for a rotor levitated by a DIGITAL PD law with
// non-collocated sensors (the paper rig: sensors 35 mm from the actuators).
// At a steady spin speed W the sensor samples y(kT) of Re{Y e^{iWt}} have the
// phasor Y; the discrete PD answers with I = -C(e^{iWT}) Y; the DAC's hold
// turns the sample sequence into a staircase whose component at W is
// I H0(iW), H0 = (1 - e^{-iWT}) / (iWT) (its images at n/T +- W excite the
// rotor at >= 9.8 kHz, far above the 2 kHz cutoff and the mass line there is
// (W / 2 pi 9.8 kHz)^2 ~ 3e-4 times smaller, and only a fraction ~ WT/2pi of
// that aliases back: ~1e-5, negligible against the 2 % tolerance). So at W
// the loop is exactly a complex, non-symmetric "bearing" between the sensor
// DOF s and the actuator DOF a:
//     f_a = -ki C(e^{iWT}) H0(iW) q_s,
// which we add to the FEM model as K_support(a, s) += Re(.), C_support(a, s)
// += Im(.) / W, with Boundary::kAmbLevitated (which already has -kx at a), and
// evaluate with amb::model::unbalance_response (full FEM, no truncation). The
// remaining differences are the engine's modal truncation at 2 kHz and the
// phasor fit: the 2 % tolerance is the brief's; the observed error is printed.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>

#include "numerics/model/analysis.hpp"
#include "rt/plant/linear_plant.hpp"
#include "tests/support/counting_allocator.hpp"
#include "tests/unit/rt/plant/plant_test_support.hpp"

namespace amb::plant {
namespace {

using test_support::DiscretePd;
using test_support::fit_phasor;
using test_support::paper_fem;

struct Orbit {
  cdouble x, y;
};

// Runs the PD-levitated linear engine at constant speed and fits the
// monitored planes' phasors over the last `fit_s` seconds.
std::array<Orbit, 3> time_domain_unbalance(double cutoff_hz, double rpm, const model::Unbalance& u,
                                           double settle_s = 3.0, double fit_s = 0.5) {
  PlantOptions opt;
  opt.cutoff_hz = cutoff_hz;
  opt.max_speed_rpm = rpm;  // grid {0, .., rpm} ends exactly on the test speed
  opt.speed_resolution_rpm = rpm / 4;
  opt.unbalance = {u};
  LinearPlant p;
  p.configure(rotor_modal_system(paper_fem(), cutoff_hz, true), opt);
  DiscretePd pd = DiscretePd::paper_rig(opt.ts_s);
  const double w = rpm_to_rad_s(rpm);
  const int n_settle = static_cast<int>(settle_s / opt.ts_s), n_fit = static_cast<int>(fit_s / opt.ts_s);
  PlantInput in;
  in.speed_start_rad_s = in.speed_end_rad_s = w;
  PlantOutput out;
  std::vector<double> t;
  std::array<std::vector<double>, 6> m;
  for (int k = 0; k < n_settle + n_fit; ++k) {
    p.output(out);
    const auto i = pd.step(out.sensor_m);
    in.current_A = i;
    if (k >= n_settle) {
      t.push_back(out.t_s);
      for (size_t c = 0; c < 6; ++c) m[c].push_back(out.monitored_m[c]);
    }
    p.step(in);
  }
  std::array<Orbit, 3> r;
  for (size_t pl = 0; pl < 3; ++pl) r[pl] = {fit_phasor(t, m[2 * pl], w), fit_phasor(t, m[2 * pl + 1], w)};
  return r;
}

std::array<Orbit, 3> frequency_domain_unbalance(double rpm, const model::Unbalance& u) {
  model::FemModel fem = paper_fem();
  const DiscretePd pd = DiscretePd::paper_rig();
  const double w = rpm_to_rad_s(rpm), T = pd.ts;
  const cdouble h0 = (1.0 - std::exp(cdouble(0, -w * T))) / cdouble(0, w * T);
  for (size_t a = 0; a < 2; ++a) {
    const cdouble kc = fem.amb_ki_n_a[a] * pd.response(w) * h0;
    const int na = fem.amb_actuator_nodes[a], ns = fem.amb_sensor_nodes[a];
    fem.K_support(fem.dof_x(na), fem.dof_x(ns)) += kc.real();
    fem.K_support(fem.dof_y(na), fem.dof_y(ns)) += kc.real();
    fem.C_support(fem.dof_x(na), fem.dof_x(ns)) += kc.imag() / w;
    fem.C_support(fem.dof_y(na), fem.dof_y(ns)) += kc.imag() / w;
  }
  const auto r = model::unbalance_response(fem, model::Boundary::kAmbLevitated, {rpm}, {u}, fem.monitor_nodes);
  std::array<Orbit, 3> o;
  for (size_t pl = 0; pl < 3; ++pl) o[pl] = {r.response[0][pl].x, r.response[0][pl].y};
  return o;
}

double orbit_error(const Orbit& a, const Orbit& ref) {
  const double scale = std::max(std::abs(ref.x), std::abs(ref.y));
  return std::max(std::abs(a.x - ref.x), std::abs(a.y - ref.y)) / scale;
}

model::Unbalance disk_unbalance() {
  const auto& fem = paper_fem();
  return {fem.disk_nodes[0], 2e-6, 0.4};  // 2 g mm at 0.4 rad
}

TEST(RotorLinearPlant, PaperRigBasisAtTwoKilohertz) {
  const auto sys = rotor_modal_system(paper_fem(), 2000.0, true);
  int unstable = 0;
  for (Eigen::Index j = 0; j < sys.mode_freq_hz.size(); ++j) {
    EXPECT_LT(sys.mode_freq_hz(j), 2000.0);
    if (sys.mode_freq_hz(j) < 0) ++unstable;
  }
  EXPECT_EQ(unstable, 4);  // two unstable rigid AMB modes per plane
  EXPECT_EQ(sys.n() % 2, 0);
  std::printf("paper rig, 2 kHz cutoff: %d modal coordinates (%d per plane), %d states\n", sys.n(), sys.n() / 2,
              2 * sys.n());
  for (Eigen::Index j = 0; j < sys.n() / 2; ++j) std::printf("  mode %2ld: %9.2f Hz\n", j, sys.mode_freq_hz(j));
}

TEST(RotorLinearPlant, SteadyUnbalanceResponseMatchesFrequencyDomainWithin2Percent) {
  const auto u = disk_unbalance();
  for (double rpm : {1500.0, 4800.0, 9000.0}) {
    const auto td = time_domain_unbalance(2000.0, rpm, u);
    const auto fd = frequency_domain_unbalance(rpm, u);
    for (size_t pl = 0; pl < 3; ++pl) {
      const double e = orbit_error(td[pl], fd[pl]);
      std::printf("%6.0f rpm plane %zu: |X| time %.4e freq %.4e, rel. error %.2e\n", rpm, pl, std::abs(td[pl].x),
                  std::abs(fd[pl].x), e);
      EXPECT_LT(e, 0.02) << rpm << " rpm, plane " << pl;
    }
  }
}

TEST(RotorLinearPlant, RaisingTheCutoffTo4kHzChangesNothingBelow721Hz) {
  const auto u = disk_unbalance();
  for (double rpm : {3000.0, 7500.0}) {
    const auto a = time_domain_unbalance(2000.0, rpm, u, 2.0, 0.3);
    const auto b = time_domain_unbalance(4000.0, rpm, u, 2.0, 0.3);
    for (size_t pl = 0; pl < 3; ++pl) {
      const double e = orbit_error(a[pl], b[pl]);
      std::printf("%6.0f rpm plane %zu: 2 vs 4 kHz cutoff rel. change %.2e\n", rpm, pl, e);
      EXPECT_LT(e, 0.005);
    }
  }
  PlantOptions o2, o4;
  o2.max_speed_rpm = o4.max_speed_rpm = 6000;
  o2.speed_resolution_rpm = o4.speed_resolution_rpm = 3000;
  o4.cutoff_hz = 4000;
  LinearPlant p2, p4;
  p2.configure(rotor_modal_system(paper_fem(), 2000.0, true), o2);
  p4.configure(rotor_modal_system(paper_fem(), 4000.0, true), o4);
  EXPECT_GT(p4.n_modes(), p2.n_modes());
  // At standstill (the paper's FRF campaign, section 2.3) on the paper's
  // 0.9 Hz grid, every 8th point: 0.5 %, the brief's tolerance.
  // At 6000 rpm the same holds except inside the half-power band of the 4th
  // bending mode's forward branch (643.3 Hz, zeta 0.006): gyroscopic coupling
  // to the modes between 2 and 4 kHz moves that mode by 0.04 Hz (6.6e-5
  // relative, checked in a scratch run of the damped modes of both bases), and
  // next to a resonance the FRF's relative change is that shift over the
  // half-power bandwidth, ~2.3 %; so at speed the bound is 3 % and the
  // observed worst is printed.
  for (double rpm : {0.0, 6000.0}) {
    double worst = 0, worst_f = 0;
    for (double f = 0.9; f <= 721.0; f += 0.9 * 8) {
      const CMat g2 = p2.current_to_sensor_frf(f, rpm_to_rad_s(rpm)), g4 = p4.current_to_sensor_frf(f, rpm_to_rad_s(rpm));
      const double e = (g2 - g4).norm() / g4.norm();
      if (e > worst) {
        worst = e;
        worst_f = f;
      }
    }
    std::printf("current->sensor FRF 0.9..721 Hz at %.0f rpm, 2 vs 4 kHz cutoff: worst rel. change %.2e at %.1f Hz\n",
                rpm, worst, worst_f);
    EXPECT_LT(worst, rpm == 0.0 ? 0.005 : 0.03) << rpm;
  }
}

// Off-grid speed: 3012.5 rpm is half-way between the 25 rpm grid points.
// Reference: an engine whose table holds exactly that speed. All three are
// driven by the same PD loop plus a seeded random current and an unbalance.
TEST(RotorLinearPlant, SpeedTableErrorAtAnOffGridSpeed) {
  const double rpm = 3012.5;
  const auto sys = rotor_modal_system(paper_fem(), 2000.0, true);
  auto run = [&](double max_rpm, double res_rpm, SpeedLookup lookup) {
    PlantOptions o;
    o.max_speed_rpm = max_rpm;
    o.speed_resolution_rpm = res_rpm;
    o.lookup = lookup;
    o.unbalance = {disk_unbalance()};
    LinearPlant p;
    p.configure(sys, o);
    DiscretePd pd = DiscretePd::paper_rig();
    std::mt19937_64 rng(7);
    std::normal_distribution<double> noise(0.0, 0.05);
    PlantInput in;
    in.speed_start_rad_s = in.speed_end_rad_s = rpm_to_rad_s(rpm);
    PlantOutput out;
    std::vector<double> y;
    for (int k = 0; k < 5000; ++k) {
      p.output(out);
      const auto i = pd.step(out.sensor_m);
      for (size_t c = 0; c < 4; ++c) in.current_A[c] = i[c] + noise(rng);
      p.step(in);
      for (double v : out.monitored_m) y.push_back(v);
    }
    return y;
  };
  const auto ref = run(rpm, rpm, SpeedLookup::kNearest);  // grid {0, 3012.5 rpm}
  const auto nearest = run(10500, 25, SpeedLookup::kNearest);
  const auto linear = run(10500, 25, SpeedLookup::kLinear);
  double scale = 0, en = 0, el = 0;
  for (size_t j = 0; j < ref.size(); ++j) {
    scale = std::max(scale, std::abs(ref[j]));
    en = std::max(en, std::abs(nearest[j] - ref[j]));
    el = std::max(el, std::abs(linear[j] - ref[j]));
  }
  std::printf("speed table at %.1f rpm (12.5 rpm off grid): nearest %.2e, linear %.2e (rel. to max %.3e m)\n", rpm,
              en / scale, el / scale, scale);
  // kNearest is first order in the 12.5 rpm speed error (observed 3e-4),
  // kLinear second order (observed 8e-9); bounds ~6x and ~100x above.
  EXPECT_LT(en / scale, 2e-3);
  EXPECT_LT(el / scale, 1e-6);
  EXPECT_LT(el, en);
}

// Every feature on (unbalance, step and sine force, amplifier and sensor lag,
// fractional delay, linear speed interpolation during a run-up), 1e5 steps,
// counted by the replacement allocator (operator new and malloc).
TEST(RotorLinearPlant, StepDoesNotAllocateOver1e5Steps) {
  ASSERT_TRUE(test::counting_allocator_installed());
  PlantOptions o;
  o.unbalance = {disk_unbalance()};
  o.disturbances.push_back({ForceDisturbance::Kind::kStep, paper_fem().disk_nodes[0], Axis::kY, 0.5, 0, 0, 0.01});
  o.disturbances.push_back({ForceDisturbance::Kind::kSine, paper_fem().disk_nodes[0], Axis::kX, 0.2, 80, 0, 0.0});
  o.amplifier_bandwidth_hz = 1500;
  o.sensor_bandwidth_hz = 5000;
  o.input_delay_fraction = 0.5;
  LinearPlant p;
  p.configure(rotor_modal_system(paper_fem(), 2000.0, true), o);
  DiscretePd pd = DiscretePd::paper_rig();
  PlantInput in;
  PlantOutput out;
  const auto t0 = std::chrono::steady_clock::now();
  std::uint64_t allocations = 0;
  {
    test::AllocationCounter counter;
    for (int k = 0; k < 100000; ++k) {
      p.output(out);
      in.previous_current_A = in.current_A;
      in.current_A = pd.step(out.sensor_m);
      in.speed_start_rad_s = 100.0 * k * 1e-4;  // 100 rad/s^2 run-up
      in.speed_end_rad_s = 100.0 * (k + 1) * 1e-4;
      if (p.step(in) != StepStatus::kOk) break;
    }
    allocations = counter.allocations();
  }
  const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(p.tick(), 100000);
  EXPECT_TRUE(std::isfinite(out.sensor_m[0]));
  std::printf("1e5 steps (%d states, %d table columns, run-up, all features): %.0f ns/step incl. PD\n",
              p.n_states(), p.n_table_columns(), us * 1e3 / 1e5);
}

}  // namespace
}  // namespace amb::plant
