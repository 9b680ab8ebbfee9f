// The linear ZOH engine against closed forms (single oscillator) and the
// rotor path against the frequency-domain model.
//
// Analytic references (single degree of freedom m x'' + c x' + k x = F(t),
// zeta = c / (2 sqrt(k m)) < 1, wd = wn sqrt(1 - zeta^2); any vibration text,
// e.g. Rao, "Mechanical Vibrations", 6th ed., sec. 2.6, 4.5, 3.4):
//   free:  x = e^{-zeta wn t} (x0 cos wd t + (v0 + zeta wn x0)/wd sin wd t)
//   step:  x = F/k (1 - e^{-zeta wn t} (cos wd t + zeta wn/wd sin wd t))
//   sine:  particular x_p = Re{F e^{i(W t + phi)} / (k - m W^2 + i c W)} plus the
//          free response that cancels x_p(0), x_p'(0).
// The engine integrates these exactly (matrix exponential), so the only error
// is round-off: ~1e-15 per step accumulating over 5000 steps, far below the
// 1e-9 relative tolerance asked for.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <functional>

#include "rt/core/error.hpp"
#include "rt/plant/linear_plant.hpp"
#include "tests/unit/rt/plant/plant_test_support.hpp"

namespace amb::plant {
namespace {

using test_support::Oscillator;

double max_err(const std::function<double(double)>& exact, LinearPlant& p, const PlantInput& in, int steps,
               double* amp = nullptr) {
  double e = 0, a = 0;
  PlantOutput out;
  for (int k = 0; k < steps; ++k) {
    p.step(in);
    p.output(out);
    const double xe = exact(out.t_s);
    e = std::max(e, std::abs(out.sensor_m[0] - xe));
    a = std::max(a, std::abs(xe));
  }
  if (amp) *amp = a;
  return e;
}

TEST(LinearPlantOscillator, FreeResponseMatchesClosedForm) {
  const Oscillator o;
  LinearPlant p;
  PlantOptions opt;
  opt.max_speed_rpm = 0;
  p.configure(o.system(), opt);
  const double x0 = 1e-3, v0 = 0.5;
  p.set_modal_state(Vec::Constant(1, x0), Vec::Constant(1, v0));
  auto exact = [&](double t) {
    return std::exp(-o.zeta() * o.wn() * t) *
           (x0 * std::cos(o.wd() * t) + (v0 + o.zeta() * o.wn() * x0) / o.wd() * std::sin(o.wd() * t));
  };
  double amp = 0;
  const double e = max_err(exact, p, PlantInput{}, 5000, &amp);
  EXPECT_LT(e, 1e-9 * amp) << "max error " << e << " amplitude " << amp;
}

TEST(LinearPlantOscillator, StepForceAndHeldCurrentMatchClosedForm) {
  const Oscillator o;
  const double F = 10.0;
  auto exact = [&](double t) {
    return F / o.k * (1 - std::exp(-o.zeta() * o.wn() * t) *
                              (std::cos(o.wd() * t) + o.zeta() * o.wn() / o.wd() * std::sin(o.wd() * t)));
  };
  {
    PlantOptions opt;
    opt.max_speed_rpm = 0;
    opt.disturbances.push_back({ForceDisturbance::Kind::kStep, 0, Axis::kX, F, 0, 0, 0.0});
    LinearPlant p;
    p.configure(o.system(), opt);
    const double e = max_err(exact, p, PlantInput{}, 5000);
    EXPECT_LT(e, 1e-9 * F / o.k) << e;
  }
  {  // the same force through the current input (ki i held)
    PlantOptions opt;
    opt.max_speed_rpm = 0;
    LinearPlant p;
    p.configure(o.system(), opt);
    PlantInput in;
    in.current_A[0] = F / o.ki;
    const double e = max_err(exact, p, in, 5000);
    EXPECT_LT(e, 1e-9 * F / o.k) << e;
  }
}

TEST(LinearPlantOscillator, FractionalDelayShiftsTheHeldInputExactly) {
  // Command switched at t = 0, delay 0.3 T: the coil force starts at 0.3 T.
  const Oscillator o;
  const double F = 10.0, f = 0.3;
  PlantOptions opt;
  opt.max_speed_rpm = 0;
  opt.input_delay_fraction = f;
  LinearPlant p;
  p.configure(o.system(), opt);
  const double tau = f * opt.ts_s;
  auto exact = [&](double t) {
    const double s = t - tau;
    if (s <= 0) return 0.0;
    return F / o.k * (1 - std::exp(-o.zeta() * o.wn() * s) *
                              (std::cos(o.wd() * s) + o.zeta() * o.wn() / o.wd() * std::sin(o.wd() * s)));
  };
  PlantInput in;
  in.current_A[0] = F / o.ki;
  PlantOutput out;
  double e = 0;
  for (int k = 0; k < 3000; ++k) {
    p.step(in);
    p.output(out);
    e = std::max(e, std::abs(out.sensor_m[0] - exact(out.t_s)));
    in.previous_current_A = in.current_A;  // from now on the command is steady
  }
  EXPECT_LT(e, 1e-9 * F / o.k) << e;
}

TEST(LinearPlantOscillator, SineForceWholeTrajectoryAndSteadyState) {
  const Oscillator o;
  const double F = 3.0, fhz = 47.0, phi = 0.7, W = 2 * kPi * fhz;
  PlantOptions opt;
  opt.max_speed_rpm = 0;
  opt.disturbances.push_back({ForceDisturbance::Kind::kSine, 0, Axis::kX, F, fhz, phi, 0.0});
  LinearPlant p;
  p.configure(o.system(), opt);
  const cdouble I(0, 1);
  const cdouble X = F * std::exp(I * phi) / (o.k - o.m * W * W + I * o.c * W);
  const double xp0 = X.real(), vp0 = (I * W * X).real();
  auto exact = [&](double t) {
    const double x0 = -xp0, v0 = -vp0;
    const double xh = std::exp(-o.zeta() * o.wn() * t) *
                      (x0 * std::cos(o.wd() * t) + (v0 + o.zeta() * o.wn() * x0) / o.wd() * std::sin(o.wd() * t));
    return (X * std::exp(I * W * t)).real() + xh;
  };
  const double e = max_err(exact, p, PlantInput{}, 20000);  // 2 s, transient included
  EXPECT_LT(e, 1e-9 * std::abs(X)) << e;
  // Steady state alone: after 16 s the transient is down by e^{-zeta wn t} =
  // e^-32 ~ 1e-14; the last 500 ticks against the particular solution only.
  for (int k = 0; k < 140000; ++k) p.step(PlantInput{});
  PlantOutput out;
  double es = 0;
  for (int k = 0; k < 500; ++k) {
    p.step(PlantInput{});
    p.output(out);
    es = std::max(es, std::abs(out.sensor_m[0] - (X * std::exp(I * W * out.t_s)).real()));
  }
  EXPECT_LT(es, 1e-9 * std::abs(X)) << es;
}

TEST(LinearPlantOscillator, RejectsNonFiniteInputAndKeepsState) {
  const Oscillator o;
  PlantOptions opt;
  opt.max_speed_rpm = 0;
  LinearPlant p;
  EXPECT_EQ(p.step(PlantInput{}), StepStatus::kNotConfigured);
  p.configure(o.system(), opt);
  p.set_modal_state(Vec::Constant(1, 1e-3), Vec::Zero(1));
  PlantInput in;
  in.current_A[0] = std::nan("");
  EXPECT_EQ(p.step(in), StepStatus::kNonFinite);
  EXPECT_EQ(p.tick(), 0);
  EXPECT_DOUBLE_EQ(p.state()(0), 1e-3);
  EXPECT_THROW(
      {
        PlantOptions bad = opt;
        bad.input_delay_fraction = 1.0;
        p.configure(o.system(), bad);
      },
      ConfigError);
}

}  // namespace
}  // namespace amb::plant
