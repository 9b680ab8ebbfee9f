// What the rig runs is what was designed and checked: the RT PID against the
// design PID's LTI realization, the plane-to-loop channel layout, and the
// paper rig levitated by the default PID through the whole loop.
#include <gtest/gtest.h>

#include <random>

#include "rt/control/pid.hpp"
#include "rt/core/error.hpp"
#include "numerics/design/pid.hpp"
#include "numerics/design/rotor/controller.hpp"
#include "numerics/design/rotor/rotor_plant.hpp"
#include "rt/io/udp_peer.hpp"
#include "numerics/model/presets.hpp"
#include "app/codec/rig_command.hpp"

namespace amb::codec {
namespace {

// Simulate the design realization y -> v and compare with the RT PID's u = -v
// on a random sequence inside the output limits. 1e-12 A: the same
// recursion in a different algebraic arrangement (double round-off only).
void compare(design::DerivativeDiscretization kind, const std::vector<control::FilterSpec>& filters = {}) {
  design::PidAxis d = design::rotor::paper_rig_pid().front();
  d.derivative = kind;
  d.filters = filters;
  d.output_limit = 1e3;  // the LTI model has no limit
  const auto ss = design::pid_realization(d);
  design::rotor::Controller f;
  f.kind = "pid";
  f.ts_s = d.ts_s;
  f.pid = {d, d};
  auto c = design::rotor::rt_controller(f, 7);
  std::mt19937 rng(42);
  std::normal_distribution<double> n(0.0, 20e-6);
  Vec x = Vec::Zero(ss.n_states());
  control::AxisVector y, u;
  double worst = 0;
  for (int k = 0; k < 2000; ++k) {
    // The RT PID primes its derivative on its first sample (no kick); the LTI
    // model starts from e[-1] = 0. Starting at y = 0 makes the two agree.
    const double yk = k == 0 ? 0.0 : n(rng);
    y.setConstant(yk);
    const Vec yv = Vec::Constant(1, yk);
    const double v = (ss.C * x + ss.D * yv)(0);
    x = ss.A * x + ss.B * yv;
    ASSERT_FALSE(control::is_error(control::controller_step(c->params, c->state, y, u)));
    worst = std::max(worst, std::abs(u(0) + v));
  }
  EXPECT_LT(worst, 1e-12);
}

TEST(RigCommand, RtPidRunsTheDesignedPidTustin) { compare(design::DerivativeDiscretization::kTustin); }
TEST(RigCommand, RtPidRunsTheDesignedPidBackwardEuler) { compare(design::DerivativeDiscretization::kBackwardEuler); }

// With measurement filters (a notch at the 1st bending mode and a
// second-order low-pass): the design realization's filter states run the
// RT section's recursion (numerics/design/pid.hpp), so the same 1e-12 A.
TEST(RigCommand, RtPidRunsTheDesignedPidWithNotchAndLowPass) {
  control::FilterSpec notch;
  notch.type = control::FilterType::kNotch;
  notch.frequency_hz = 49.0;
  notch.damping = 0.15;
  notch.depth_db = 20.0;
  control::FilterSpec lp;
  lp.type = control::FilterType::kLowPass;
  lp.frequency_hz = 1200.0;
  lp.damping = 0.6;
  compare(design::DerivativeDiscretization::kTustin, {notch, lp});
}

// The state-space part too: the RT parallel controller built from a PID +
// LQG1 controller file against the design's LTI model of the same file
// (parallel(PID, LQG), y -> v, u = -v), on the x plane (loop channels 0, 2)
// with random inputs. 1e-9 A: a 6-state filter iterated 2000 times with
// different summation orders.
TEST(RigCommand, RtParallelControllerRunsTheDesignedPidPlusLqg) {
  const auto j = run_design_command("design-lqg", {{"preset", "paper-rig"}, {"lqg", {{"preset", "LQG1"}}}});
  design::rotor::Controller f = controller_from_json(j);
  for (auto& p : f.pid) p.output_limit = 1e3;  // the LTI model has no limit
  const auto model = design::rotor::controller_realization(f, 2);
  auto c = design::rotor::rt_controller(f, 9);
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 20e-6);
  Vec x = Vec::Zero(model.n_states());
  control::AxisVector y, u;
  double worst = 0, scale = 0;
  for (int k = 0; k < 2000; ++k) {
    const double a = k == 0 ? 0.0 : n(rng), b = k == 0 ? 0.0 : n(rng);
    y << a, 0.0, b, 0.0;  // A x, A y, B x, B y
    const Vec yv = (Vec(2) << a, b).finished();
    const Vec v = model.C * x + model.D * yv;
    x = model.A * x + model.B * yv;
    ASSERT_FALSE(control::is_error(control::controller_step(c->params, c->state, y, u)));
    worst = std::max({worst, std::abs(u(0) + v(0)), std::abs(u(2) + v(1))});
    scale = std::max({scale, std::abs(v(0)), std::abs(v(1))});
  }
  EXPECT_LT(worst, 1e-9 * std::max(1.0, scale)) << "scale " << scale;
}

TEST(RigCommand, PlaneControllerIsLaidOutOnBothPlanes) {
  DiscreteStateSpace p;
  p.ts_s = 1e-4;
  p.A = Mat::Identity(1, 1) * 0.5;
  p.B = (Mat(1, 2) << 1, 2).finished();
  p.C = (Mat(2, 1) << 3, 4).finished();
  p.D = (Mat(2, 2) << 5, 6, 7, 8).finished();
  const auto s = design::rotor::plane_to_loop_layout(p);
  ASSERT_EQ(s.n_states(), 2);
  // Plane x uses loop channels 0 (A x) and 2 (B x); plane y 1 and 3.
  EXPECT_EQ(s.B(0, 0), 1);
  EXPECT_EQ(s.B(0, 2), 2);
  EXPECT_EQ(s.B(1, 1), 1);
  EXPECT_EQ(s.B(1, 3), 2);
  EXPECT_EQ(s.D(2, 0), 7);
  EXPECT_EQ(s.D(3, 3), 8);
  EXPECT_EQ(s.D(0, 1), 0);  // no cross-plane coupling
  EXPECT_EQ(s.C(3, 1), 4);
}

// The default PID levitates the simulated paper rig at 1500 rpm with a
// 1e-5 kg m disk unbalance; the orbit stays well inside the 0.25 mm
// clearance (the frequency-domain response there is a few um).
TEST(RigCommand, DefaultPidLevitatesThePaperRigInTheLoop) {
  const auto out = run_rig({{"seconds", 1.0}, {"speed_rpm", 1500}, {"unbalance_kg_m", 1e-5}});
  EXPECT_EQ(out.at("lifecycle"), "levitated");
  EXPECT_EQ(out.at("fault"), "none");
  EXPECT_EQ(out.at("ticks_executed"), 10000);
  for (const auto& v : out.at("max_abs_sensor_um")) {
    EXPECT_GT(v.get<double>(), 0.01);  // the unbalance does move it
    EXPECT_LT(v.get<double>(), 50.0);
  }
}

// PID + LQG1 from the design command runs on the rig: swapped in at the
// first tick (controller id 2 active), levitated, no fault.
TEST(RigCommand, PidPlusLqgIsSwappedInAndLevitates) {
  const auto lqg = run_design_command("design-lqg", {{"preset", "paper-rig"}, {"lqg", {{"preset", "LQG1"}}}});
  const auto out = run_rig({{"seconds", 1.0}, {"speed_rpm", 1500}, {"unbalance_kg_m", 1e-5}, {"controller", lqg}});
  EXPECT_EQ(out.at("lifecycle"), "levitated");
  EXPECT_EQ(out.at("fault"), "none");
  EXPECT_EQ(out.at("active_controller_id"), 2);
  EXPECT_EQ(out.at("swaps"), 1);
}

// The udp path end to end: the loop on one side, the simulated paper rig
// behind a UdpRigPeer on loopback on the other, the default PID levitating
// it over the wire for 0.5 s of rig time with every packet accounted for.
TEST(RigCommand, PaperRigLevitatesOverUdp) {
  io::SimBackend sim(paper_rig_sim_config(model::paper_rig()));
  io::UdpRigPeer peer(io::UdpRigPeerConfig{}, sim);
  peer.start();
  const auto out = run_rig({{"seconds", 0.5}, {"io", "udp"}, {"peer_port", peer.local_port()},
                            {"udp_timeout_us", 1e6}});
  peer.stop();
  EXPECT_EQ(out.at("lifecycle"), "levitated") << out.dump();
  EXPECT_EQ(out.at("fault"), "none");
  EXPECT_EQ(out.at("udp").at("packets_ok"), 5000);
  EXPECT_EQ(out.at("udp").at("lost"), 0);
}

// A controller too soft to overcome kx lets the rotor run into its touchdown
// bearing: the loop trips and latches the fault.
TEST(RigCommand, TooSoftAControllerTripsTouchdown) {
  nlohmann::json c = {{"format", "amb-controller/1"}, {"kind", "pid"}, {"ts_s", 1e-4},
                      {"pid", {{{"kp", 1000.0}, {"ki", 0.0}, {"kd", 2.0}, {"derivative_cutoff_hz", 2000.0}, {"output_limit", 2.0}}}}};
  const auto out = run_rig({{"seconds", 1.0}, {"speed_rpm", 1500}, {"unbalance_kg_m", 1e-5}, {"controller", c}});
  EXPECT_EQ(out.at("lifecycle"), "fault");
  EXPECT_EQ(out.at("fault"), "touchdown");
}

TEST(RigCommand, BadRequestsAreRefusedWithTheField) {
  try {
    run_rig({{"speed_rpm", 12000}});
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/speed_rpm");
  }
  try {
    run_rig({{"seconds", 1.0}, {"colour", "red"}});
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/colour");
  }
}

}  // namespace
}  // namespace amb::codec
