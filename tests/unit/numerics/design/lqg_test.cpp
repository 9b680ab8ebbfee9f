// Parallel LQG with modal weighting (paper Eq. (9), Table 2 parameters).
#include "numerics/design/lqg.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include "rt/core/error.hpp"
#include "numerics/design/interconnect.hpp"
#include "numerics/design/lqr.hpp"
#include "test_systems.hpp"

namespace amb::design {
namespace {

Mat ones2(double v) { return Mat::Constant(2, 2, v); }

/// Table 2 of the paper: q1 = 150 [1 1; 1 1], q2 = q3 = 50 [..], others 0.2 [..],
/// R = 0.1 I, Qe = 150 I, Re = 0.05 I, Gn = 0.7 I.
LqgSpec table2_spec() {
  LqgSpec s;
  s.q_mod = {ones2(150), ones2(50), ones2(50)};
  s.q_default = ones2(0.2);
  s.r = 0.1 * Mat::Identity(2, 2);
  s.re = 0.05 * Mat::Identity(2, 2);
  s.qe_scale = 150;
  s.gn_scale = 0.7;
  s.reduced_order = 6;
  s.ts_s = 1e-4;
  return s;
}

/// A stable 20-state 2x2 plant standing in for the PID-stabilised rotor:
/// 10 lightly damped modes 8 Hz .. 1.2 kHz (companion form, badly scaled).
StateSpace stable_plant() { return testing::modal_companion(10, 2, 2, 77, 8, 1200, 0.05, 0.005); }

/// Greedy matching of two pole sets; returns the worst relative distance.
double match_poles(const CVec& got, const CVec& want) {
  std::vector<bool> used(static_cast<std::size_t>(got.size()), false);
  double worst = 0;
  for (Eigen::Index i = 0; i < want.size(); ++i) {
    double best = 1e300;
    Eigen::Index bj = -1;
    for (Eigen::Index j = 0; j < got.size(); ++j) {
      if (used[static_cast<std::size_t>(j)]) continue;
      const double d = std::abs(got(j) - want(i));
      if (d < best) { best = d; bj = j; }
    }
    if (bj >= 0) used[static_cast<std::size_t>(bj)] = true;
    worst = std::max(worst, best / std::max(std::abs(want(i)), 1.0));
  }
  return worst;
}

TEST(Lqg, SeparationPrinciple) {
  const auto plant = stable_plant();
  const auto r = design_lqg(plant, table2_spec());
  // plant (original coordinates) with u = -v, v = K(s) y
  const auto cl = feedback(plant, r.controller_full, -1);
  Eigen::EigenSolver<Mat> es(cl.A, false);
  CVec want(r.regulator_poles.size() + r.estimator_poles.size());
  want << r.regulator_poles, r.estimator_poles;
  // 40 closed-loop poles up to ~8e3 rad/s of a similarity-transformed
  // block-triangular matrix: 1e-8 relative
  EXPECT_LE(match_poles(es.eigenvalues(), want), 1e-8);
  EXPECT_LE(r.lqr_residual, 1e-10);
  EXPECT_LE(r.kalman_residual, 1e-10);
}

TEST(Lqg, BalancedWeightEqualsModalWeight) {
  // Eq. (9): LQR in balanced coordinates with T_bal^-T Q_mod T_bal^-1 is the
  // LQR in modal coordinates with Q_mod: K_modal = K_bal * Tinv_bal.
  const auto plant = stable_plant();
  const auto r = design_lqg(plant, table2_spec());
  const auto km = lqr(r.modal.sys.A, r.modal.sys.B, r.Q_mod, 0.1 * Mat::Identity(2, 2));
  const Mat k_from_bal = r.K * r.balanced.Tinv;
  EXPECT_LE((km.K - k_from_bal).norm(), 1e-7 * km.K.norm());
  // q1 sits on the lowest mode's block
  EXPECT_EQ(r.Q_mod(0, 0), 150.0);
  EXPECT_EQ(r.Q_mod(2, 3), 50.0);
  EXPECT_EQ(r.Q_mod(19, 18), 0.2);
}

TEST(Lqg, ReducedControllerKeepsDcGainAndBound) {
  const auto plant = stable_plant();
  const auto r = design_lqg(plant, table2_spec());
  ASSERT_EQ(r.controller_reduced.A.rows(), 6);
  const auto& kf = r.controller_full;
  const auto& kr = r.controller_reduced;
  const Mat dc_full = kf.D - kf.C * kf.A.partialPivLu().solve(kf.B);
  const Mat dc_red = kr.D - kr.C * kr.A.partialPivLu().solve(kr.B);
  EXPECT_LE((dc_full - dc_red).norm(), 1e-9 * dc_full.norm());  // SPA: exact DC match
  EXPECT_LE(r.hinf_error, r.error_bound * (1 + 1e-8));
  EXPECT_NEAR(r.error_bound, 2 * r.hsv_controller.tail(14).sum(), 1e-12 * r.error_bound);
  // Tustin keeps the DC gain (z = 1 <-> s = 0)
  const auto& kd = r.controller_discrete;
  const Mat I = Mat::Identity(kd.A.rows(), kd.A.rows());
  const Mat dc_d = kd.D + kd.C * (I - kd.A).partialPivLu().solve(kd.B);
  EXPECT_LE((dc_d - dc_red).norm(), 1e-9 * dc_red.norm());
  EXPECT_DOUBLE_EQ(kd.ts_s, 1e-4);
}

TEST(Lqg, TruncationOptionAndNoReduction) {
  auto spec = table2_spec();
  spec.reduction = ReductionMethod::kTruncation;
  spec.discretization = ControllerDiscretization::kZoh;
  const auto r = design_lqg(stable_plant(), spec);
  EXPECT_EQ(r.controller_reduced.A.rows(), 6);
  EXPECT_LE(r.hinf_error, r.error_bound * (1 + 1e-8));
  spec.reduced_order = 0;
  const auto f = design_lqg(stable_plant(), spec);
  EXPECT_EQ(f.controller_reduced.A.rows(), 20);
}

void expect_field(const LqgSpec& spec, const StateSpace& plant, const std::string& field) {
  try {
    design_lqg(plant, spec);
    FAIL() << "expected ConfigError for " << field;
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), field) << e.what();
  }
}

TEST(Lqg, MalformedInputsNameTheField) {
  const auto plant = stable_plant();
  {
    auto s = table2_spec();
    Mat q(2, 2);
    q << 1, 0.5, 0.4, 1;  // not symmetric
    s.q_mod = {ones2(1), ones2(1), ones2(1), q};
    expect_field(s, plant, "/q_mod/3");
  }
  {
    auto s = table2_spec();
    Mat q(2, 2);
    q << -1, 0, 0, 1;  // indefinite
    s.q_mod = {ones2(1), q};
    expect_field(s, plant, "/q_mod/1");
  }
  {
    auto s = table2_spec();
    Mat q(2, 2);
    q << 1, 2, 2, 5;  // |off-diagonal| > a diagonal entry (paper's rule)
    s.q_mod = {q};
    expect_field(s, plant, "/q_mod/0");
  }
  {
    auto s = table2_spec();
    s.q_mod = {Mat::Identity(3, 3)};  // wrong block size
    expect_field(s, plant, "/q_mod/0");
  }
  {
    auto s = table2_spec();
    s.q_mod.assign(11, ones2(1));  // 11 weights for 10 modal blocks
    expect_field(s, plant, "/q_mod");
  }
  {
    auto s = table2_spec();
    s.r = Mat::Zero(2, 2);
    expect_field(s, plant, "/r");
  }
  {
    auto s = table2_spec();
    s.re = Mat::Identity(3, 3);
    expect_field(s, plant, "/re");
  }
  {
    auto s = table2_spec();
    s.gn = Mat::Identity(5, 5);
    expect_field(s, plant, "/gn");
  }
  {
    auto s = table2_spec();
    s.ts_s = 0;
    expect_field(s, plant, "/ts_s");
  }
  {
    auto unstable = plant;
    unstable.A(1, 1) = +1.0;  // negative damping on the first mode
    expect_field(table2_spec(), unstable, "/plant");
  }
}

}  // namespace
}  // namespace amb::design
