// The RT-path functions of rt/control must not allocate: 1e5 steps of each,
// counted by the replacement allocator (tests/support). This TU additionally
// turns on Eigen's own runtime check, so an Eigen heap allocation inside code
// inlined here also aborts.
#undef NDEBUG
#define EIGEN_RUNTIME_NO_MALLOC
#include <gtest/gtest.h>

#include <random>

#include "rt/control/controller.hpp"
#include "tests/support/counting_allocator.hpp"

namespace amb::control {
namespace {

constexpr int kTicks = 100'000;

PidConfig pid_cfg() {
  PidConfig cfg;
  cfg.ts_s = 1e-4;
  for (auto& a : cfg.axis) {
    a.kp_A_per_m = 3000.0;
    a.ki_A_per_m_s = 5e4;
    a.kd_A_s_per_m = 4.0;
    a.derivative_cutoff_hz = 2000.0;
    a.u_min_A = -2.0;
    a.u_max_A = 2.0;
  }
  return cfg;
}

DiscreteStateSpace random_ss(int n) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> d(-1.0, 1.0);
  DiscreteStateSpace ss;
  ss.A = Mat::NullaryExpr(n, n, [&] { return d(rng); });
  ss.A *= 0.9 / ss.A.eigenvalues().cwiseAbs().maxCoeff();
  ss.B = Mat::NullaryExpr(n, 4, [&] { return d(rng); });
  ss.C = Mat::NullaryExpr(4, n, [&] { return d(rng); });
  ss.D = Mat::NullaryExpr(4, 4, [&] { return 0.1 * d(rng); });
  ss.ts_s = 1e-4;
  return ss;
}

OutputLimits limits() {
  OutputLimits l;
  l.u_min_A.setConstant(-2.0);
  l.u_max_A.setConstant(2.0);
  return l;
}

// Deterministic measurements (no allocation to produce them).
AxisVector measurement(int k) {
  const double t = k * 1e-4;
  return AxisVector(1e-5 * std::sin(300 * t), 2e-5 * std::cos(170 * t), -1e-5 * std::sin(90 * t), 3e-6);
}

TEST(NoAllocation, CounterSeesAKnownAllocation) {
  ASSERT_TRUE(test::counting_allocator_installed());
  test::AllocationCounter counter;
  auto* p = new double[10];
  test::escape(p);
  delete[] p;
  Vec v(100);  // Eigen heap storage goes through malloc
  test::escape(v.data());
  EXPECT_EQ(counter.allocations(), 2u);
  EXPECT_EQ(counter.bytes(), 10 * sizeof(double) + 100 * sizeof(double));
}

TEST(NoAllocationDeathTest, EigenCheckIsActiveInThisTranslationUnit) {
  EXPECT_DEATH(
      {
        test::EigenNoMallocScope no_malloc;
        Vec v(1000);
        test::escape(v.data());
      },
      "");
}

TEST(NoAllocation, PidStep) {
  const PidParams p = make_pid_params(pid_cfg());
  PidState s;
  AxisVector u, acc = AxisVector::Zero();
  test::AllocationCounter counter;
  test::EigenNoMallocScope no_malloc;
  for (int k = 0; k < kTicks; ++k) {
    pid_step(p, s, measurement(k), u);
    acc += u;
  }
  EXPECT_EQ(counter.allocations(), 0u);
  EXPECT_EQ(counter.deallocations(), 0u);
  EXPECT_TRUE(acc.allFinite());
}

TEST(NoAllocation, PidStepWithMeasurementFilters) {
  PidConfig cfg = pid_cfg();
  for (auto& a : cfg.axis) {
    a.n_filters = kMaxFilters;
    for (auto& f : a.filters) f.frequency_hz = 80.0;  // notches (the default type)
    a.filters[3].type = FilterType::kLowPass;
    a.filters[3].frequency_hz = 1500.0;
  }
  const PidParams p = make_pid_params(cfg);
  PidState s;
  AxisVector u, acc = AxisVector::Zero();
  test::AllocationCounter counter;
  test::EigenNoMallocScope no_malloc;
  for (int k = 0; k < kTicks; ++k) {
    pid_step(p, s, measurement(k), u);
    acc += u;
  }
  EXPECT_EQ(counter.allocations(), 0u);
  EXPECT_EQ(counter.deallocations(), 0u);
  EXPECT_TRUE(acc.allFinite());
}

TEST(NoAllocation, StateSpaceStep6And24States) {
  for (int n : {6, kMaxStates}) {
    const StateSpaceParams p = make_state_space_params(random_ss(n));
    StateSpaceState s = make_state_space_state(p);
    AxisVector u;
    double acc = 0.0;
    test::AllocationCounter counter;
    test::EigenNoMallocScope no_malloc;
    for (int k = 0; k < kTicks; ++k) {
      state_space_step(p, s, measurement(k), u);
      acc += u[0];
    }
    EXPECT_EQ(counter.allocations(), 0u) << n;
    EXPECT_EQ(counter.deallocations(), 0u) << n;
    EXPECT_TRUE(std::isfinite(acc));
  }
}

TEST(NoAllocation, ParallelStep) {
  const ParallelParams p = make_parallel_params(pid_cfg(), random_ss(6), limits());
  ParallelState s = make_parallel_state(p);
  AxisVector u;
  test::AllocationCounter counter;
  test::EigenNoMallocScope no_malloc;
  for (int k = 0; k < kTicks; ++k) parallel_step(p, s, measurement(k), u);
  EXPECT_EQ(counter.allocations(), 0u);
  EXPECT_EQ(counter.deallocations(), 0u);
}

// Swap path at the control level: every 10th tick the active controller
// changes (carry_over + step), cycling through all three kinds.
TEST(NoAllocation, ControllerStepAndCarryOver) {
  Controller cs[3] = {make_pid_controller(1, pid_cfg()), make_parallel_controller(2, pid_cfg(), random_ss(6), limits()),
                      make_state_space_controller(3, random_ss(8), limits())};
  int active = 0;
  AxisVector u;
  test::AllocationCounter counter;
  test::EigenNoMallocScope no_malloc;
  for (int k = 0; k < kTicks; ++k) {
    if (k % 10 == 0) {
      const int next = (active + 1) % 3;
      carry_over(cs[active], cs[next]);
      active = next;
    }
    controller_step(cs[active], measurement(k), u);
  }
  EXPECT_EQ(counter.allocations(), 0u);
  EXPECT_EQ(counter.deallocations(), 0u);
}

}  // namespace
}  // namespace amb::control
