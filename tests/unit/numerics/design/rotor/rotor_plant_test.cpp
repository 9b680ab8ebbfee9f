// The rotor design plant: pieces against closed forms.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "rt/core/error.hpp"
#include "numerics/design/checks.hpp"
#include "numerics/design/interconnect.hpp"
#include "numerics/design/rotor/paper_lqg.hpp"
#include "numerics/design/rotor/rotor_plant.hpp"
#include "numerics/model/presets.hpp"

namespace amb::design::rotor {
namespace {

cdouble eval(const StateSpace& s, cdouble sv) {
  const Eigen::Index n = s.A.rows();
  const CMat M = sv * CMat::Identity(n, n) - s.A.cast<cdouble>();
  return (s.C.cast<cdouble>() * M.partialPivLu().solve(s.B.cast<cdouble>()) + s.D.cast<cdouble>())(0, 0);
}

// Pade [n/n] of e^{-s tau}: all-pass (|H| = 1 exactly for a real-coefficient
// P(-s)/P(s)) and the phase error of order (w tau)^{2n+1}; at w tau = 0.5 the
// [3/3] phase error is about 0.5^7/ (something ~ 1e4) -> below 1e-5 rad.
TEST(PadeDelay, AllPassWithPhaseOfThePureDelay) {
  const double tau = 150e-6;
  const auto d = pade_delay(tau, 3);
  for (double w : {100.0, 1000.0, 0.5 / tau}) {
    const cdouble h = eval(d, cdouble(0, w));
    EXPECT_NEAR(std::abs(h), 1.0, 1e-12) << w;
    EXPECT_NEAR(std::arg(h), -w * tau, 1e-5) << w;
  }
  EXPECT_THROW(pade_delay(tau, 0), ConfigError);
}

// The continuous PID equals kp + ki/s + kd s/(1 + s/wf) at any s.
TEST(PidContinuous, MatchesTheTransferFunction) {
  PidAxis p;
  p.kp = 2e4;
  p.ki = 3e5;
  p.kd = 12;
  p.derivative_cutoff_hz = 1500;
  const auto c = pid_continuous(p);
  const double wf = 2 * kPi * p.derivative_cutoff_hz;
  for (double w : {1.0, 300.0, 5000.0}) {
    const cdouble s(0, w);
    const cdouble expected = p.kp + p.ki / s + p.kd * s / (1.0 + s / wf);
    EXPECT_LT(std::abs(eval(c, s) - expected) / std::abs(expected), 1e-12) << w;
  }
}

// At low frequency the digital loop is transparent: the plane plant's DC gain
// equals the rotor's static compliance through the AMB gains, which follows
// from the modal model alone: G(0) = -C A^-1 B of the rotor part (amplifier
// and sensor have unit DC gain, a delay has none). 1e-9: two exact solves.
TEST(PlanePlant, DcGainIsTheRotorsAndDiscreteMatchesContinuousAtLowFrequency) {
  const auto m = model::assemble(model::paper_rig());
  const auto loop = paper_rig_loop();
  const auto p = plane_plant(m, loop);
  const auto& r = p.rotor.ss;
  const Mat G0_rotor = -(r.C.topRows(2) * r.A.partialPivLu().solve(r.B.leftCols(2)));
  const Mat G0 = -(p.continuous.C * p.continuous.A.partialPivLu().solve(p.continuous.B)) + p.continuous.D;
  EXPECT_LT((G0 - G0_rotor).norm() / G0_rotor.norm(), 1e-9);
  // Discrete at z = 1 equals the continuous DC gain (ZOH preserves DC).
  const Eigen::Index nd = p.discrete.A.rows();
  const Mat Gd0 = p.discrete.C * (Mat::Identity(nd, nd) - p.discrete.A).partialPivLu().solve(p.discrete.B) + p.discrete.D;
  EXPECT_LT((Gd0 - G0).norm() / G0.norm(), 1e-8);
  // The open-loop AMB rotor is unstable (two real unstable rigid modes).
  EXPECT_GT(closed_loop_stability(p.discrete, static_gain(Mat::Zero(2, 2), loop.ts_s)).max_modulus, 1.0);
}

TEST(PidStabilised, DefaultPidLevitatesThePaperRig) {
  const auto m = model::assemble(model::paper_rig());
  const auto p = plane_plant(m, paper_rig_loop());
  const auto st = closed_loop_stability(p.discrete, pid_realization(paper_rig_pid()));
  EXPECT_TRUE(st.stable) << st.max_modulus;
  const auto s = pid_stabilised(p, paper_rig_pid());
  // Continuous counterpart stable too (needed for the LQG design).
  Eigen::EigenSolver<Mat> es(s.continuous.A);
  EXPECT_LT(es.eigenvalues().real().maxCoeff(), 0.0);
  EXPECT_THROW(pid_stabilised(p, {paper_rig_pid().front()}), ConfigError);
}

TEST(DigitalLoop, BadValuesNameTheField) {
  DigitalLoop l;
  l.ts_s = 0;
  try {
    validate(l);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/ts_s");
  }
  l = DigitalLoop{};
  l.computation_delay_samples = -1;
  try {
    validate(l);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/computation_delay_samples");
  }
}

}  // namespace
}  // namespace amb::design::rotor

namespace amb::design::rotor {
namespace {

// Fig. 9's pattern on the paper rig in closed loop with the default PID:
// three forward critical speeds below 10,000 rpm, the first a lightly damped
// (bending) mode, the 2nd and 3rd (bearing modes) within 10% of each other.
// (The paper's first is near 3000 rpm; ours is at ~4700 rpm, see
// docs/PAPER_RIG.md -- not asserted here because it does not hold.)
TEST(ClosedLoopCampbell, PaperRigShowsThreeCriticalSpeedsWithTheSecondAndThirdClose) {
  const auto m = model::assemble(model::paper_rig());
  std::vector<double> rpm;
  for (int k = 0; k <= 60; ++k) rpm.push_back(200.0 * k);
  const auto c = closed_loop_campbell(m, paper_rig_loop(), paper_rig_pid(), rpm, 8);
  std::vector<model::CriticalSpeed> fwd;
  for (const auto& s : c.critical_speeds)
    if (s.whirl == model::Whirl::kForward && s.speed_rpm > 500 && s.speed_rpm < 10000) fwd.push_back(s);
  ASSERT_EQ(fwd.size(), 3u);
  EXPECT_LT(std::abs(fwd[2].speed_rpm / fwd[1].speed_rpm - 1.0), 0.10);
  const auto& first = c.branches[static_cast<size_t>(fwd[0].branch)];
  EXPECT_LT(first.zeta.front(), 0.1);  // a lightly damped (bending) mode
  EXPECT_GT(c.branches[static_cast<size_t>(fwd[1].branch)].zeta.front(), first.zeta.front());
}

// The PID-levitated rig has overdamped branches (the integrator poles, made
// slightly complex by the gyroscopic coupling of the planes, zeta ~ 1): they
// used to be reported as critical speeds at 0.004 and 99 rpm. Every critical
// speed must lie on a resonant branch (zeta < 1/sqrt(2) on both sides of the
// crossing), and none may lie below the lowest closed-loop mode of the rotor
// that can resonate: no resonant branch of this rig is below 50 Hz = 3000 rpm
// (free-free 1st bending 75 Hz, bearing modes ~100 Hz), so 1000 rpm is a
// generous floor.
TEST(ClosedLoopCampbell, OverdampedBranchesGiveNoCriticalSpeed) {
  const auto m = model::assemble(model::paper_rig());
  std::vector<double> rpm;
  for (int k = 0; k <= 100; ++k) rpm.push_back(100.0 * k);
  const auto c = closed_loop_campbell(m, paper_rig_loop(), paper_rig_pid(), rpm, 8);
  ASSERT_FALSE(c.critical_speeds.empty());
  for (const auto& s : c.critical_speeds) {
    EXPECT_GT(s.speed_rpm, 1000.0);
    const auto& b = c.branches[static_cast<size_t>(s.branch)];
    const auto i = static_cast<size_t>(std::upper_bound(rpm.begin(), rpm.end(), s.speed_rpm) - rpm.begin());
    ASSERT_GT(i, 0u);
    for (size_t j : {i - 1, std::min(i, rpm.size() - 1)}) EXPECT_LT(b.zeta[j], model::kResonantZetaLimit);
  }
}

// A controller mode the loop cancels is not the rotor's. A general filter
// section with its zeros on its poles (F = 1) on every axis adds four
// closed-loop poles at 50 Hz, zeta 0.3, that no rotor force excites and no
// displacement shows; they used to be four "mixed" critical speeds at
// 2,862 rpm and confused the branch tracking. With them cancelled, the
// diagram equals the one without the section: the same critical speeds and
// whirls, the speeds to 1e-6 relative. Measured: at most 8e-8 (0.5 mrpm at
// 6,403 rpm); the rotor's eigenvalues move by rounding of a loop matrix that
// spans 1 to 1e5 rad/s (Pade delay, lags) plus a cluster of four equal poles.
TEST(ClosedLoopCampbell, ACancelledControllerModeIsNeitherBranchNorCritical) {
  const auto m = model::assemble(model::paper_rig());
  std::vector<double> rpm;
  for (int k = 0; k <= 60; ++k) rpm.push_back(200.0 * k);
  auto pid = paper_rig_pid();
  const auto plain = closed_loop_campbell(m, paper_rig_loop(), pid, rpm, 8);
  for (auto& p : pid) {
    control::FilterSpec f;
    f.type = control::FilterType::kBiquad;
    f.frequency_hz = f.zero_frequency_hz = 50.0;
    f.damping = f.zero_damping = 0.3;
    p.filters = {f};
  }
  const auto filtered = closed_loop_campbell(m, paper_rig_loop(), pid, rpm, 8);
  ASSERT_EQ(filtered.critical_speeds.size(), plain.critical_speeds.size());
  for (size_t k = 0; k < plain.critical_speeds.size(); ++k) {
    EXPECT_NEAR(filtered.critical_speeds[k].speed_rpm, plain.critical_speeds[k].speed_rpm,
                1e-6 * plain.critical_speeds[k].speed_rpm)
        << k;
    EXPECT_EQ(filtered.critical_speeds[k].whirl, plain.critical_speeds[k].whirl) << k;
  }
}

}  // namespace
}  // namespace amb::design::rotor

namespace amb::design::rotor {
namespace {

// The closed-loop steady-state unbalance response (full FEM + the loop's
// frequency response at 1x) against two things it does not use: the
// closed-loop Campbell diagram's first forward critical speed (4723 rpm,
// eigenvalues of the pseudo-modal state-space loop) and the time-domain
// run-up on the simulated rig (peak at 4750 rpm, docs/PAPER_RIG.md). The disk's
// response must peak within 2 % of 4723 rpm: the unbalance peak of a mode
// with zeta 0.029 sits at wn / sqrt(1 - 2 zeta^2), 0.08 % above it, and the
// 25 rpm grid adds at most 0.5 %.
TEST(ClosedLoopUnbalance, DiskPeakIsAtTheFirstForwardCriticalSpeed) {
  const auto m = model::assemble(model::paper_rig());
  std::vector<double> rpm;
  for (double s = 3000; s <= 7000; s += 25) rpm.push_back(s);
  const auto u = closed_loop_unbalance_response(m, paper_rig_loop(), paper_rig_pid(), rpm,
                                                {{m.disk_nodes.front(), 1e-5, 0.0}}, m.monitor_nodes);
  size_t best = 0;
  for (size_t k = 0; k < rpm.size(); ++k)
    if (u.response[k][1].major_m > u.response[best][1].major_m) best = k;
  EXPECT_NEAR(rpm[best], 4723.0, 0.02 * 4723.0);
  // Unbalance at the disk, the disk's orbit is the largest at its own critical.
  EXPECT_GT(u.response[best][1].major_m, u.response[best][0].major_m);
  EXPECT_GT(u.response[best][1].major_m, u.response[best][2].major_m);
}

TEST(ClosedLoopUnbalance, NeedsOnePidPerAmb) {
  const auto m = model::assemble(model::paper_rig());
  EXPECT_THROW(closed_loop_unbalance_response(m, paper_rig_loop(), {paper_rig_pid().front()}, {1000.0},
                                              {{m.disk_nodes.front(), 1e-5, 0.0}}, m.monitor_nodes),
               ConfigError);
}

}  // namespace
}  // namespace amb::design::rotor

namespace amb::design::rotor {
namespace {

// Smallest singular value of the closed loop's dynamic stiffness at s, in a
// scaled form of order one: with the amplifier, sensor and delay left out,
// the loop is the projected rotor with the continuous PID alone,
//   Z(s) = s^2 Mr + s (Cr + W Gr) + Kr + Bq H(s) Cq,  H = kp + ki/s + kd s wf/(s + wf),
// (u = -H y, f = ki u; Mr = I for the mass-normalised basis), and a closed-loop
// pole is a root of det Z. Scaled by S = diag(1/sqrt(max(Kr_jj, |s|^2))) so each
// row is O(1) and sigma_min measures the relative distance to singularity.
double loop_singularity(const model::FemModel& m, const Mat& T, const std::vector<PidAxis>& pid, double w,
                        cdouble s) {
  const auto b = model::Boundary::kAmbLevitated;
  const Mat Mr = T.transpose() * m.M * T, Kr = T.transpose() * m.K(b) * T;
  const Mat Dr = T.transpose() * (m.C(b) + w * m.G) * T;
  const Mat Bq = T.transpose() * m.amb_current_input(), Cq = m.displacement_output(m.amb_sensor_nodes) * T;
  const Eigen::Index na = static_cast<Eigen::Index>(pid.size());
  CMat H = CMat::Zero(2 * na, 2 * na);
  for (Eigen::Index c = 0; c < 2 * na; ++c) {
    const auto& p = pid[static_cast<size_t>(c % na)];
    const double wf = 2 * kPi * p.derivative_cutoff_hz;
    H(c, c) = p.kp + p.ki / s + p.kd * s * wf / (s + wf);
  }
  CMat Z = s * s * Mr.cast<cdouble>() + s * Dr.cast<cdouble>() + Kr.cast<cdouble>() +
           Bq.cast<cdouble>() * H * Cq.cast<cdouble>();
  Vec sc(Z.rows());
  for (Eigen::Index j = 0; j < sc.size(); ++j) sc(j) = 1.0 / std::sqrt(std::max(std::abs(Kr(j, j)), std::norm(s)));
  Z = sc.asDiagonal() * Z * sc.asDiagonal();
  Eigen::JacobiSVD<CMat> svd(Z);
  return svd.singularValues().minCoeff();
}

// campbell-cl's loop elements: with the amplifier lag, the sensor lag and the
// delay left out, every branch point is a pole of the rotor with the PID
// alone, checked on det Z(s) = 0 built from the FEM matrices and the PID's
// transfer function (no state-space interconnection). The scaled sigma_min
// moves about one for one with a relative pole error (the lags move the poles
// by ~0.6 % and give ~1e-2), and its own rounding floor here is ~5e-8 (moving
// a pole by 1e-9 relative leaves it unchanged): 1e-6 is 20x the floor and
// means the poles agree to ~1e-6 relative. With the elements kept (the
// default), the same check must fail by far (> 1e-4).
TEST(ClosedLoopCampbell, WithoutLagsAndDelayThePolesAreThoseOfTheRotorWithItsPidAlone) {
  const auto m = model::assemble(model::paper_rig());
  const auto pid = paper_rig_pid();
  const std::vector<double> rpm = {1000.0, 6000.0};
  const Mat T = model::pseudo_modal_basis(m, model::Boundary::kAmbLevitated, 24);
  auto worst_and_best = [&](const LoopElements& el) {
    const auto c = closed_loop_campbell(m, paper_rig_loop(), pid, rpm, 6, 24, el);
    double worst = 0, best = 1e300;
    for (const auto& br : c.branches)
      for (size_t k = 0; k < rpm.size(); ++k) {
        if (!std::isfinite(br.freq_hz[k])) continue;
        const double wd = 2 * kPi * br.freq_hz[k], z = br.zeta[k], wn = wd / std::sqrt(1 - z * z);
        const double sv = loop_singularity(m, T, pid, rpm_to_rad_s(rpm[k]), cdouble(-z * wn, wd));
        worst = std::max(worst, sv);
        best = std::min(best, sv);
      }
    return std::pair<double, double>{worst, best};
  };
  EXPECT_LT(worst_and_best({false, false, false}).first, 1e-6);
  EXPECT_GT(worst_and_best({}).second, 1e-4);
}

}  // namespace
}  // namespace amb::design::rotor
