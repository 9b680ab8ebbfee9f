// The modal, batched engine against the dense one it is derived from.
//
// Reference: LinearPlant::step, the engine the live loop runs (itself tested
// against closed forms and an exact discretisation in linear_plant_test.cpp).
// Every lane of a ModalPlant runs the same closed loop (the decentralised PD of
// plant_test_support.hpp plus a sine on one channel) as its own dense plant,
// and the outputs must agree to rounding.
//
// Tolerance: the modal path rounds differently (z = V^-1 x, products in
// another order), so agreement is to cond(V) x eps x the loop's error
// amplification. cond(V) is ~2e3-7e3 here (printed, after balancing), eps
// 2.2e-16; the tests ask 1e-11 of the largest output over the run (measured:
// 4e-14 to 6e-14, generic and AVX2 kernels alike), which
// still fails on any real mistake (a wrong column, a missed feedthrough, a
// sign in a 2x2 block: those are 1e-3 and more).
#include <gtest/gtest.h>

#include <cmath>

#include "rt/core/error.hpp"
#include "rt/plant/modal_plant.hpp"
#include "plant_test_support.hpp"
#include "tests/support/counting_allocator.hpp"

namespace amb::plant {
namespace {

using test_support::DiscretePd;
using test_support::paper_fem;

struct Case {
  double amp_hz = 1500.0, sens_hz = 5000.0, delay_fraction = 0.0;
  bool residual = true, unbalance = false, disturbances = false;
  int grid = 0;  // speed-table entry
};

PlantOptions options(const Case& c) {
  PlantOptions o;
  o.amplifier_bandwidth_hz = c.amp_hz;
  o.sensor_bandwidth_hz = c.sens_hz;
  o.input_delay_fraction = c.delay_fraction;
  o.max_speed_rpm = 3000;
  if (c.unbalance) o.unbalance.push_back({paper_fem().disk_nodes.front(), 1e-5, 0.3});
  if (c.disturbances) {
    o.disturbances.push_back({ForceDisturbance::Kind::kStep, 3, Axis::kY, 2.0, 0, 0, 0.01});
    o.disturbances.push_back({ForceDisturbance::Kind::kSine, 5, Axis::kX, 1.5, 230.0, 0.4, 0.02});
  }
  return o;
}

/// Excitation of lane b: a sine on channel b % 4, its own frequency.
double excitation(int lane, int channel, std::int64_t k) {
  if (channel != lane % 4) return 0.0;
  return 0.05 * std::sin(2 * kPi * (37.0 + 61.0 * lane) * 1e-4 * static_cast<double>(k));
}

struct Outcome {
  double max_abs_y = 0, max_diff = 0;
};

// Each lane against its own dense plant, both in the PD loop for `ticks`.
Outcome compare(const Case& c, int lanes, int ticks, KernelIsa isa = KernelIsa::kAuto) {
  LinearPlant dense_proto;
  dense_proto.configure(rotor_modal_system(paper_fem(), 2000.0, true, c.residual), options(c));
  const double speed = dense_proto.tick_map(c.grid).speed_rad_s;
  EXPECT_GE(dense_proto.exact_grid_index(speed), 0);
  ModalPlant modal;
  modal.configure(dense_proto, speed, lanes, isa);
  std::printf("  modal form: %d states, residual %.2e, cond(V) %.2e, isa %s\n", modal.n_states(),
              modal.decomposition_residual(), modal.basis_condition(),
              modal.isa() == KernelIsa::kAvx2 ? "avx2" : "generic");
  std::vector<LinearPlant> dense(static_cast<size_t>(lanes), dense_proto);
  std::vector<DiscretePd> pd_d(static_cast<size_t>(lanes), DiscretePd::paper_rig());
  std::vector<DiscretePd> pd_m = pd_d;
  std::vector<std::array<double, 4>> prev_d(static_cast<size_t>(lanes)), prev_m = prev_d;
  Outcome r;
  PlantOutput od, om;
  for (int k = 0; k < ticks; ++k) {
    for (int b = 0; b < lanes; ++b) {
      auto& d = dense[static_cast<size_t>(b)];
      d.output(od);
      modal.output(b, om);
      for (int ch = 0; ch < 4; ++ch) {
        const auto i = static_cast<size_t>(ch);
        for (double v : {od.sensor_m[i], od.coil_current_A[i] * 1e-3, od.actuator_m[i]}) r.max_abs_y = std::max(r.max_abs_y, std::abs(v));
        r.max_diff = std::max({r.max_diff, std::abs(od.sensor_m[i] - om.sensor_m[i]),
                               1e-3 * std::abs(od.coil_current_A[i] - om.coil_current_A[i]),
                               std::abs(od.actuator_m[i] - om.actuator_m[i])});
      }
      for (size_t m = 0; m < 6; ++m) r.max_diff = std::max(r.max_diff, std::abs(od.monitored_m[m] - om.monitored_m[m]));
      PlantInput in;
      in.speed_start_rad_s = in.speed_end_rad_s = speed;
      in.previous_current_A = prev_d[static_cast<size_t>(b)];
      in.current_A = pd_d[static_cast<size_t>(b)].step(od.sensor_m);
      std::array<double, 4> um = pd_m[static_cast<size_t>(b)].step(om.sensor_m);
      for (int ch = 0; ch < 4; ++ch) {
        in.current_A[static_cast<size_t>(ch)] += excitation(b, ch, k);
        um[static_cast<size_t>(ch)] += excitation(b, ch, k);
      }
      EXPECT_EQ(d.step(in), StepStatus::kOk);
      modal.set_current(b, um, prev_m[static_cast<size_t>(b)]);
      prev_d[static_cast<size_t>(b)] = in.current_A;
      prev_m[static_cast<size_t>(b)] = um;
    }
    EXPECT_EQ(modal.step(), StepStatus::kOk);
  }
  std::printf("  %d lanes x %d ticks: max |y| %.3e, max |y_modal - y_dense| %.3e (relative %.2e)\n", lanes, ticks,
              r.max_abs_y, r.max_diff, r.max_diff / r.max_abs_y);
  return r;
}

constexpr double kTol = 1e-11;

TEST(ModalPlant, MatchesTheDenseStepAtStandstillWithLagsAndResiduals) {
  const Outcome r = compare(Case{}, 5, 6000);
  EXPECT_GT(r.max_abs_y, 1e-7);
  EXPECT_LT(r.max_diff, kTol * r.max_abs_y);
}

TEST(ModalPlant, MatchesWithFractionalDelayUnbalanceAndDisturbancesAtSpeed) {
  Case c;
  c.delay_fraction = 0.35;
  c.unbalance = true;
  c.disturbances = true;
  c.grid = 80;  // 2,000 rpm: x and y planes coupled by the gyroscopics
  const Outcome r = compare(c, 3, 6000);
  EXPECT_LT(r.max_diff, kTol * r.max_abs_y);
}

TEST(ModalPlant, MatchesWithoutLagsOrResiduals) {
  Case c;
  c.amp_hz = 0;
  c.sens_hz = 0;
  c.disturbances = true;
  c.residual = false;
  const Outcome plain = compare(c, 2, 4000);
  EXPECT_LT(plain.max_diff, kTol * plain.max_abs_y);
  c.residual = true;  // the current feedthrough on the held command (no amplifier state)
  const Outcome r = compare(c, 2, 4000);
  EXPECT_LT(r.max_diff, kTol * r.max_abs_y);
}

// The two kernels: the same arithmetic except FMA contraction, so they agree
// to rounding: each within 1e-11 of the dense step as above (measured 5.9e-14
// generic, 5.85e-14 AVX2).
TEST(ModalPlant, GenericAndAvx2KernelsAgreeToRounding) {
  if (!cpu_has_avx2_fma()) GTEST_SKIP() << "no AVX2 + FMA on this CPU";
  const Outcome g = compare(Case{}, 8, 3000, KernelIsa::kGeneric);
  const Outcome a = compare(Case{}, 8, 3000, KernelIsa::kAvx2);
  EXPECT_LT(g.max_diff, kTol * g.max_abs_y);
  EXPECT_LT(a.max_diff, kTol * a.max_abs_y);
}

TEST(ModalPlant, RefusesOffGridSpeedsAndBadLaneCounts) {
  LinearPlant dense;
  dense.configure(rotor_modal_system(paper_fem(), 2000.0, true), options(Case{}));
  ModalPlant m;
  EXPECT_THROW(m.configure(dense, 0.5 * dense.tick_map(1).speed_rad_s, 2), ConfigError);
  EXPECT_THROW(m.configure(dense, 0.0, 0), ConfigError);
  EXPECT_NO_THROW(m.configure(dense, 0.0, 1, KernelIsa::kGeneric));
}

TEST(ModalPlant, StepAndOutputDoNotAllocate) {
  ASSERT_TRUE(test::counting_allocator_installed());
  LinearPlant dense;
  Case c;
  c.unbalance = c.disturbances = true;
  c.delay_fraction = 0.2;
  dense.configure(rotor_modal_system(paper_fem(), 2000.0, true), options(c));
  ModalPlant m;
  m.configure(dense, dense.tick_map(40).speed_rad_s, 8);
  PlantOutput out;
  std::array<double, 4> u{0.01, -0.02, 0.03, 0.0};
  test::AllocationCounter counter;
  for (int k = 0; k < 2000; ++k) {
    for (int b = 0; b < 8; ++b) {
      m.output(b, out);
      m.set_current(b, u, u);
    }
    if (m.step() != StepStatus::kOk) break;
  }
  EXPECT_EQ(counter.allocations(), 0u);
  EXPECT_EQ(m.tick(), 2000);
}

}  // namespace
}  // namespace amb::plant
