// The PID's measurement filters (rt/control/biquad.hpp) against their
// closed forms: a Tustin section pre-warped at w reproduces the continuous
// prototype exactly at w, so the notch's gain at its centre is
// 10^(-depth/20) and the low-pass's is 1/(2 zeta); every section has DC gain
// 1. Then the recursion itself (a sine at the centre, run through
// biquad_step), priming, the PID with filters, and bad input.
#include "rt/control/biquad.hpp"

#include <gtest/gtest.h>

#include <array>
#include <complex>

#include "rt/control/controller.hpp"

namespace amb::control {
namespace {

constexpr double kTs = 1e-4;

std::complex<double> response(const Biquad& b, double f_hz) {
  const std::complex<double> z = std::polar(1.0, 2.0 * kPi * f_hz * kTs);
  const std::complex<double> zi = 1.0 / z;
  return (b.b0 + b.b1 * zi + b.b2 * zi * zi) / (1.0 + b.a1 * zi + b.a2 * zi * zi);
}

FilterSpec notch(double f, double zeta, double depth) {
  FilterSpec s;
  s.type = FilterType::kNotch;
  s.frequency_hz = f;
  s.damping = zeta;
  s.depth_db = depth;
  return s;
}

FilterSpec lowpass(double f, double zeta) {
  FilterSpec s;
  s.type = FilterType::kLowPass;
  s.frequency_hz = f;
  s.damping = zeta;
  return s;
}

// 1e-12: a handful of double operations on O(1) coefficients; tan() of the
// pre-warp is the only transcendental step.
TEST(Biquad, NotchGainAtItsCentreAndDcAreTheClosedForms) {
  for (double f : {49.0, 120.0, 1500.0, 4000.0}) {
    for (double depth : {6.0, 20.0, 60.0}) {
      const Biquad b = make_biquad(notch(f, 0.2, depth), kTs, "/f");
      EXPECT_NEAR(std::abs(response(b, f)), std::pow(10.0, -depth / 20.0), 1e-12) << f << " Hz, " << depth << " dB";
      EXPECT_NEAR(std::abs(response(b, 0.0)), 1.0, 1e-12);
      // Far from the centre the notch passes: at f/10 and (where below
      // Nyquist) 3 f the gain is within 1 % of 1 for zeta 0.2 (closed form:
      // |F(j w/10)| = 0.9992 for 60 dB).
      EXPECT_NEAR(std::abs(response(b, f / 10)), 1.0, 1e-2);
    }
  }
}

TEST(Biquad, LowPassGainAtTheCornerIsOneOverTwoZeta) {
  for (double zeta : {0.3, 0.7071067811865476, 1.5}) {
    const Biquad b = make_biquad(lowpass(800.0, zeta), kTs, "/f");
    EXPECT_NEAR(std::abs(response(b, 800.0)), 1.0 / (2.0 * zeta), 1e-12);
    EXPECT_NEAR(std::arg(response(b, 800.0)), -kPi / 2, 1e-12);  // the prototype's -90 deg at w
    EXPECT_NEAR(std::abs(response(b, 0.0)), 1.0, 1e-12);
  }
}

// The general section against its closed form at the pre-warp frequency w
// (the pole frequency): F(jw) = (w/wz)^2 (wz^2 - w^2 + 2 j zeta_z wz w) /
// (2 j zeta w^2), evaluated here by hand; DC gain 1; zeros above the poles
// lag (the phase-shifting use), below them lead; zeros on the poles pass.
TEST(Biquad, GeneralSectionMatchesItsClosedFormAtThePoles) {
  for (const auto& [fp, zp, fz, zz] : {std::array<double, 4>{45.0, 0.2, 60.0, 0.2},
                                       std::array<double, 4>{120.0, 0.5, 80.0, 0.05},
                                       std::array<double, 4>{700.0, 0.3, 700.0, 0.3}}) {
    FilterSpec spec;
    spec.type = FilterType::kBiquad;
    spec.frequency_hz = fp;
    spec.damping = zp;
    spec.zero_frequency_hz = fz;
    spec.zero_damping = zz;
    const Biquad b = make_biquad(spec, kTs, "/f");
    const double w = 2 * kPi * fp, wz = 2 * kPi * fz;
    const std::complex<double> j(0, 1);
    const std::complex<double> expected =
        (w * w) / (wz * wz) * (wz * wz - w * w + 2.0 * j * zz * wz * w) / (2.0 * j * zp * w * w);
    EXPECT_NEAR(std::abs(response(b, fp) - expected), 0.0, 1e-12 * std::abs(expected)) << fp << " / " << fz;
    EXPECT_NEAR(std::abs(response(b, 0.0)), 1.0, 1e-12);
    if (fz > fp) {
      EXPECT_LT(std::arg(response(b, fp)), -0.5);  // lag at the poles
    } else if (fz < fp) {
      EXPECT_GT(std::arg(response(b, fp)), 0.5);  // lead
    } else {
      EXPECT_NEAR(std::abs(response(b, 3 * fp) - 1.0), 0.0, 1e-12);  // zeros on the poles: F = 1
    }
  }
}

// The recursion (not just the coefficients): a unit sine at the notch centre,
// run for 2 s (the poles decay as exp(-zeta w t), 1e-27 after 2 s at 49 Hz,
// zeta 0.1), leaves an amplitude of 10^(-depth/20). 1e-9: the sampled
// sine's peak is read on samples, which sit within (w T)^2 / 8 = 1.2e-5 of
// the true peak, so the amplitude is taken by projection on sin and cos.
TEST(Biquad, TheRecursionPassesTheClosedFormAmplitudeAtTheCentre) {
  const double f = 49.0, depth = 26.0;
  const Biquad b = make_biquad(notch(f, 0.1, depth), kTs, "/f");
  BiquadState s;
  const int n = 20000, tail = 10000;  // last 1 s: 49 whole periods
  double sc = 0, cc = 0;
  for (int k = 0; k < n; ++k) {
    const double t = k * kTs;
    const double y = biquad_step(b, s, std::sin(2 * kPi * f * t));
    if (k >= n - tail) {
      sc += y * std::sin(2 * kPi * f * t);
      cc += y * std::cos(2 * kPi * f * t);
    }
  }
  const double amp = 2.0 * std::hypot(sc, cc) / tail;
  EXPECT_NEAR(amp, std::pow(10.0, -depth / 20.0), 1e-9);
}

TEST(Biquad, PrimedSectionHoldsAConstantInputWithoutATransient) {
  const Biquad b = make_biquad(notch(80.0, 0.05, 30.0), kTs, "/f");
  BiquadState s;
  EXPECT_NEAR(biquad_prime(b, s, 3e-4), 3e-4, 1e-18);
  for (int k = 0; k < 1000; ++k) EXPECT_NEAR(biquad_step(b, s, 3e-4), 3e-4, 1e-17);
}

// A PID with a notch starts on a displaced rotor without a derivative kick:
// the first command equals kp e + ki T e (the filter is primed, v = 0).
TEST(Biquad, PidWithFiltersStartsWithoutAKick) {
  PidConfig cfg;
  cfg.ts_s = kTs;
  for (auto& a : cfg.axis) {
    a.kp_A_per_m = 5000;
    a.ki_A_per_m_s = 3e4;
    a.kd_A_s_per_m = 6;
    a.u_min_A = -5;
    a.u_max_A = 5;
    a.n_filters = 2;
    a.filters[0] = notch(49.0, 0.2, 20.0);
    a.filters[1] = lowpass(900.0, 0.5);
  }
  const PidParams p = make_pid_params(cfg);
  PidState st;
  AxisVector y = AxisVector::Constant(1e-4), u;
  ASSERT_EQ(pid_step(p, st, y, u), StepStatus::kOk);
  EXPECT_NEAR(u(0), -(5000 * 1e-4 + 3e4 * kTs * 1e-4), 1e-12);
}

TEST(Biquad, BadFiltersAreRefusedWithTheirField) {
  auto field = [](const FilterSpec& f) {
    try {
      make_biquad(f, kTs, "/pid/0/filters/1");
    } catch (const ConfigError& e) {
      return e.field();
    }
    return std::string("accepted");
  };
  EXPECT_EQ(field(notch(5000.0, 0.1, 20)), "/pid/0/filters/1/frequency_hz");  // at Nyquist
  EXPECT_EQ(field(notch(-1.0, 0.1, 20)), "/pid/0/filters/1/frequency_hz");
  EXPECT_EQ(field(notch(100.0, 0.0, 20)), "/pid/0/filters/1/damping");
  EXPECT_EQ(field(notch(100.0, 0.1, 0.0)), "/pid/0/filters/1/depth_db");
  FilterSpec general;
  general.type = FilterType::kBiquad;
  general.zero_frequency_hz = 6000.0;
  EXPECT_EQ(field(general), "/pid/0/filters/1/zero_frequency_hz");
  general.zero_frequency_hz = 80.0;
  general.zero_damping = -0.1;
  EXPECT_EQ(field(general), "/pid/0/filters/1/zero_damping");
  EXPECT_EQ(field(lowpass(100.0, 11.0)), "/pid/0/filters/1/damping");
  EXPECT_EQ(field(lowpass(100.0, 0.5)), "accepted");
  PidConfig cfg;
  cfg.axis[2].n_filters = kMaxFilters + 1;
  try {
    make_pid_params(cfg);
    ADD_FAILURE() << "accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/axis/2/filters");
  }
}

// A swap to the same filters keeps their states (the command continues as
// if nothing happened); a swap to other filters primes them afresh.
TEST(Biquad, CarryOverKeepsTheStatesOfTheSameFiltersOnly) {
  PidConfig cfg;
  cfg.ts_s = kTs;
  for (auto& a : cfg.axis) {
    a.kp_A_per_m = 5000;
    a.kd_A_s_per_m = 6;
    a.u_min_A = -5;
    a.u_max_A = 5;
    a.n_filters = 1;
    a.filters[0] = notch(49.0, 0.2, 20.0);
  }
  Controller a = make_pid_controller(1, cfg), same = make_pid_controller(2, cfg);
  cfg.axis[0].filters[0].frequency_hz = 60.0;
  Controller other = make_pid_controller(3, cfg);
  AxisVector u;
  for (int k = 0; k < 500; ++k) {
    const AxisVector y = AxisVector::Constant(1e-5 * std::sin(2 * kPi * 30.0 * k * kTs));
    controller_step(a.params, a.state, y, u);
  }
  carry_over(a, same);
  carry_over(a, other);
  for (int i = 0; i < kAxes; ++i) {
    const auto k = static_cast<std::size_t>(i);
    EXPECT_TRUE(same.state.parts.pid.axis[k].filter_primed);
    EXPECT_EQ(same.state.parts.pid.axis[k].filter[0].s1, a.state.parts.pid.axis[k].filter[0].s1);
  }
  EXPECT_FALSE(other.state.parts.pid.axis[0].filter_primed);  // its filter changed
  EXPECT_TRUE(other.state.parts.pid.axis[1].filter_primed);   // axis 1 kept the 49 Hz notch
}

}  // namespace
}  // namespace amb::control
