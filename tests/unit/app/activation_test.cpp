// The activation check judges the running profile, not a default preset.
// Checked against what the check's code did not produce: the simulated rig
// itself (RigSession: the exact-ZOH pseudo-modal plant of rt/plant, another
// basis and another code path) -- a controller the check refuses must
// actually lose the rotor there, and one it accepts must hold it.
#include "app/activation.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "numerics/campaign/rig_session.hpp"
#include "numerics/design/checks.hpp"
#include "numerics/design/pid.hpp"
#include "rt/io/sim_backend.hpp"
#include "app/codec/campaign_commands.hpp"
#include "app/codec/rig_command.hpp"
#include "tests/support/marginal_pid.hpp"

namespace amb::app {
namespace {

design::rotor::Controller pid_file(double kp_scale) {
  design::rotor::Controller f;
  f.kind = "pid";
  f.name = "PID x" + std::to_string(kp_scale);
  f.pid = design::rotor::paper_rig_pid();
  for (auto& p : f.pid) p.kp *= kp_scale;
  return f;
}

RigProfile stiffer_magnets(double kx_scale) {
  RigProfile p = paper_rig_profile();
  p.kx_scale = kx_scale;
  p.source = "validation run (kx +" + std::to_string(static_cast<int>(std::lround((kx_scale - 1) * 100))) + " %)";
  return p;
}

// Largest |x| at the AMB sensors over `seconds` on a simulated rig whose
// magnets have `kx_scale` times the nominal negative stiffness (with sensor
// noise: a rotor exactly at rest in an unstable equilibrium would stay there).
double simulated_max_displacement(const design::rotor::Controller& f, double kx_scale, double seconds) {
  campaign::SimRig rig = codec::request_sim_rig(nlohmann::json{{"preset", "paper-rig"},
                                                               {"rig", {{"kx_scale", kx_scale}, {"noise_rms_m", 0.5e-6}}},
                                                               {"controller", codec::to_json(f)}});
  campaign::RigSession s(rig);
  double worst = 0;
  const auto n = static_cast<std::int64_t>(seconds / 1e-4);
  try {
    s.run(n, [&](const loop::TelemetryFrame& fr) {
      for (double x : fr.displacement_m) worst = std::max(worst, std::isfinite(x) ? std::abs(x) : 1.0);
    });
  } catch (const campaign::RigFault&) {
    return 1.0;  // the loop tripped: touchdown, over-current or sensor fault
  }
  return worst;
}

TEST(Activation, ChannelNamesArePlanesAndBearings) {
  EXPECT_EQ(channel_names(2), (std::vector<std::string>{"AMB 1 x", "AMB 2 x", "AMB 1 y", "AMB 2 y"}));
}

// At 0 rpm the two-plane plant is two copies of the x-plane loop: the same
// closed-loop poles as the per-plane design plant (within the basis
// difference, 24 pseudo-modes vs 10 modes: 1e-4 in |z|).
TEST(Activation, AtRestTheTwoPlanePlantAgreesWithThePlanePlant) {
  const RigProfile p = paper_rig_profile();
  const auto fem = p.fem();
  const auto plane = design::rotor::plane_plant(fem, p.loop);
  const auto pid = design::pid_realization(design::rotor::paper_rig_pid());
  const double plane_modulus = design::closed_loop_stability(plane.discrete, pid).max_modulus;
  const auto two = design::rotor::plant_at_speed(fem, p.loop, 0.0, p.basis_modes);
  ASSERT_EQ(two.n_inputs(), 4);
  const double two_modulus = design::closed_loop_stability(two, two_plane_controller(pid_file(1.0), 2)).max_modulus;
  EXPECT_NEAR(two_modulus, plane_modulus, 1e-4);
}

TEST(Activation, SafePidOnTheNominalRigIsStableEverywhereAndNamesItsChannels) {
  const auto r = check_activation(paper_rig_profile(), pid_file(1.0), 3000.0, LoopTiming{});
  ASSERT_FALSE(r.speeds.empty());
  for (const auto& s : r.speeds) EXPECT_TRUE(s.stable) << s.speed_rpm << " rpm |z| " << s.max_pole_modulus;
  EXPECT_EQ(r.speeds.back().speed_rpm, 10000.0);
  ASSERT_EQ(r.channels.size(), 4u);
  EXPECT_EQ(r.channels[2].name, "AMB 1 y");
  EXPECT_NE(r.decision, Decision::kRefuse) << r.detail;
  const auto j = to_json(r);
  EXPECT_EQ(j.at("profile").at("source"), "nominal");
  std::printf("safe PID on the nominal rig: %s (%s), zone %c, min delay margin %.3g ms, %.0f ms\n",
              to_string(r.decision), r.reason.c_str(), r.zone, r.min_delay_margin_s * 1e3, r.elapsed_s * 1e3);
}

// The drive reports 3000 rpm as 3000.0000000000005 (rad/s -> rpm): the grid
// merges it into its 3000 rpm point, and the margins are those of that point
// -- the same as at exactly 3000 rpm (an exact lookup of the current speed read
// past the end of the plants, and the README's activation answered 422).
TEST(Activation, ACurrentSpeedJustOffAGridPointUsesThatPoint) {
  const auto exact = check_activation(paper_rig_profile(), pid_file(1.0), 3000.0, LoopTiming{});
  const auto off = check_activation(paper_rig_profile(), pid_file(1.0), 3000.0000000000005, LoopTiming{});
  ASSERT_EQ(off.channels.size(), exact.channels.size());
  ASSERT_EQ(off.speeds.size(), exact.speeds.size());
  for (std::size_t i = 0; i < off.channels.size(); ++i) {
    EXPECT_EQ(off.channels[i].sensitivity_peak, exact.channels[i].sensitivity_peak) << off.channels[i].name;
    EXPECT_EQ(off.channels[i].at_speed_rpm, exact.channels[i].at_speed_rpm);
  }
  EXPECT_EQ(off.decision, exact.decision);
}

// The must-show: stable on the nominal rig, unstable on a validated
// model with kx 40 % higher -- refused there with the poles, accepted on the
// nominal profile; and the simulated rig agrees with both verdicts.
TEST(Activation, ControllerStableOnNominalButNotOnTheRunningProfileIsRefused) {
  const RigProfile nominal = paper_rig_profile(), stiff = stiffer_magnets(1.4);
  const auto scale = testing::marginal_kp_scale(nominal, stiff);
  ASSERT_TRUE(scale) << "kx +40 % should need more proportional gain";
  const auto f = pid_file(*scale);
  const auto accepted = check_activation(nominal, f, 0.0, LoopTiming{});
  EXPECT_NE(accepted.decision, Decision::kRefuse) << accepted.detail;
  const auto refused = check_activation(stiff, f, 0.0, LoopTiming{});
  EXPECT_EQ(refused.decision, Decision::kRefuse);
  EXPECT_EQ(refused.reason, "unstable");
  ASSERT_FALSE(refused.speeds.front().unstable_poles.size() == 0);
  EXPECT_GE(std::abs(refused.speeds.front().unstable_poles[0]), 1.0);
  EXPECT_NE(refused.detail.find("validation run (kx +40 %)"), std::string::npos) << refused.detail;
  // An override turns a refusal into an acceptance only where the policy
  // allows it (ambd: while the trial window is on).
  EXPECT_EQ(check_activation(stiff, f, 0.0, LoopTiming{}, {}, std::string("I know")).decision, Decision::kRefuse);
  ActivationPolicy lenient;
  lenient.refusals_overridable = true;
  const auto forced = check_activation(stiff, f, 0.0, LoopTiming{}, lenient, std::string("model is off"));
  EXPECT_EQ(forced.decision, Decision::kAcceptWithOverride);
  EXPECT_EQ(forced.reason, "unstable");
  // The simulated rig: levitated on nominal magnets, lost with kx +40 %.
  EXPECT_LT(simulated_max_displacement(f, 1.0, 1.0), 0.2e-3);
  // |z| = 1.0004: an e-fold per ~0.25 s from the 0.5 um noise, so 4 s to lose it.
  EXPECT_GT(simulated_max_displacement(f, 1.4, 4.0), 0.25e-3);
  std::printf("kp x%.3f: nominal %s; kx +40 %%: %s (check %.0f ms)\n", *scale, to_string(accepted.decision),
              refused.detail.c_str(), refused.elapsed_s * 1e3);
}

TEST(Activation, ZoneCNeedsAnOverrideWithAReason) {
  const auto base = check_activation(paper_rig_profile(), pid_file(1.0), 0.0, LoopTiming{});
  if (base.zone != 'C') GTEST_SKIP() << "the default PID is in zone " << base.zone;
  EXPECT_EQ(base.decision, Decision::kNeedsOverride);
  EXPECT_EQ(base.reason, "iso14839_zone_C");
  const auto o = check_activation(paper_rig_profile(), pid_file(1.0), 0.0, LoopTiming{}, {}, std::string("trial run"));
  EXPECT_EQ(o.decision, Decision::kAcceptWithOverride);
  ASSERT_TRUE(o.override_reason);
  EXPECT_EQ(*o.override_reason, "trial run");
}

// On hardware the loop's own lateness is delay: a margin below the measured
// p99.9 latency + compute time is refused; the same numbers on a simulated
// rig (rig time advances per computed tick) are reported, not judged.
TEST(Activation, DelayMarginBelowTheMeasuredTimingIsRefusedOnHardware) {
  const auto base = check_activation(paper_rig_profile(), pid_file(1.0), 0.0, LoopTiming{});
  ASSERT_TRUE(std::isfinite(base.min_delay_margin_s));
  LoopTiming late{true, base.min_delay_margin_s * 0.7, base.min_delay_margin_s * 0.4};
  const auto hw = check_activation(paper_rig_profile(), pid_file(1.0), 0.0, late);
  EXPECT_EQ(hw.decision, Decision::kRefuse);
  EXPECT_EQ(hw.reason, "delay_margin");
  late.deadline_paced = false;
  EXPECT_NE(check_activation(paper_rig_profile(), pid_file(1.0), 0.0, late).reason, "delay_margin");
}

TEST(Activation, ProfileFromJsonRefusesBadInputWithAPointer) {
  try {
    (void)profile_from_json(nlohmann::json{{"kx_scale", -1}}, "/profile");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field().rfind("/profile", 0), 0u) << e.field();
  }
  const auto p = profile_from_json(nlohmann::json{{"preset", "paper-rig"}, {"kx_scale", 1.4}, {"loop", {{"delay_s", 150e-6}}}});
  EXPECT_DOUBLE_EQ(p.kx_scale, 1.4);
  EXPECT_NEAR(p.loop.computation_delay_samples, 1.5, 1e-12);
  EXPECT_EQ(simulated_truth_profile(nlohmann::json{{"kx_scale", 1.12}, {"delay_s", 150e-6}}).source, "simulated truth");
}

}  // namespace
}  // namespace amb::app
