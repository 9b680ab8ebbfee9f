// FRF campaign on the simulated paper rig: the estimator against the exact
// discrete FRF of the simulated loop, thread-count invariance, the refusal
// of bad parameters, and the multisine option.
#include "numerics/campaign/frf_campaign.hpp"

#include <gtest/gtest.h>

#include <cstdio>

#include "rt/core/error.hpp"
#include "numerics/design/rotor/controller.hpp"
#include "numerics/design/rotor/rotor_plant.hpp"
#include "numerics/ident/excitation.hpp"
#include "numerics/model/presets.hpp"
#include "app/codec/rig_command.hpp"

namespace amb::campaign {
namespace {

SimRig paper_rig(double noise_rms_m = 0.0, double kx_scale = 1.0, double ki_scale = 1.0, double delay_s = 1e-4) {
  SimRig r;
  r.backend = codec::paper_rig_sim_config(model::paper_rig(), noise_rms_m, 7);
  r.backend.plant.max_speed_rpm = 25;  // standstill campaign
  r.backend.chain.kx_scale = kx_scale;
  r.backend.chain.ki_scale = ki_scale;
  r.backend.chain.delay_s = delay_s;
  design::rotor::Controller pid;
  pid.kind = "pid";
  pid.ts_s = 1e-4;
  pid.pid = design::rotor::paper_rig_pid();
  r.safe_controller = [pid] { return design::rotor::rt_controller(pid, 1); };
  return r;
}

std::vector<double> frequency_grid_for_test() { return {5.0, 10.0, 20.0, 40.0, 80.0, 160.0}; }

double rel_error(const CMat& g, const CMat& exact) { return (g - exact).norm() / exact.norm(); }

// With the discard long enough for every closed-loop transient to decay
// (slowest pole |z| = 0.9991: 30,000 samples leave e^-27 ~ 2e-12 of it), the
// sine fit of a steady discrete sinusoid is exact, so G = Y U^+ must equal the
// exact discrete FRF of the simulated plant up to rounding: 1e-6 relative (in
// the Frobenius norm of the 4 x 4 matrix, whose cross-plane entries are 0) is
// the bound; rounding alone would give ~1e-10.
TEST(FrfCampaign, EstimatorIsExactOnANoiseFreeRigOnceTransientsDecay) {
  const SimRig rig = paper_rig();
  FrfCampaignConfig c;
  c.frequencies_hz = {0.9, 12.0, 60.0, 75.0, 140.0, 251.0, 376.0, 611.0, 721.0};
  c.record_samples = 40000;
  c.discard_samples = 30000;
  c.pause_samples = 0;
  const auto res = run_frf_campaign(rig, c);
  const io::SimBackend backend(rig.backend);
  const auto exact = exact_frf(backend, c.frequencies_hz);
  double worst = 0;
  for (size_t k = 0; k < exact.size(); ++k) {
    worst = std::max(worst, rel_error(res.points[k].G, exact[k]));
    EXPECT_LT(rel_error(res.points[k].G, exact[k]), 1e-6) << c.frequencies_hz[k] << " Hz";
    // In-plane entries: a clean sine, coherence 1 (cross-plane outputs carry
    // no response at standstill, coherence 0).
    for (int i = 0; i < 4; ++i) EXPECT_GT(res.points[k].coherence(i, i), 1 - 1e-9) << c.frequencies_hz[k];
  }
  std::printf("transients decayed: worst relative FRF error %.3e\n", worst);
  RecordProperty("worst_relative_error", std::to_string(worst));
}

// The paper's record lengths (11,000 samples, 2,000 discarded) leave part of
// the transient in the record; the bias is largest near the lightly damped
// resonances. Reported (stdout and test properties), bounded loosely: it must
// be visible (> the exact case) and below 50 %.
TEST(FrfCampaign, PaperRecordLengthsLeaveATransientBiasNearResonances) {
  const SimRig rig = paper_rig();
  FrfCampaignConfig c;
  c.frequencies_hz = {5.0, 60.0, 75.0, 251.0, 376.0, 611.0};
  const auto res = run_frf_campaign(rig, c);
  const io::SimBackend backend(rig.backend);
  const auto exact = exact_frf(backend, c.frequencies_hz);
  double worst = 0;
  for (size_t k = 0; k < exact.size(); ++k) {
    const double e = rel_error(res.points[k].G, exact[k]);
    std::printf("paper records: %.1f Hz relative FRF bias %.3e\n", c.frequencies_hz[k], e);
    worst = std::max(worst, e);
  }
  RecordProperty("worst_relative_bias", std::to_string(worst));
  EXPECT_GT(worst, 1e-6);
  EXPECT_LT(worst, 0.5);
}

TEST(FrfCampaign, SameNumbersWhateverTheThreadCount) {
  const SimRig rig = paper_rig(0.5e-6);
  FrfCampaignConfig c;
  c.frequencies_hz = {3.0, 80.0, 300.0};
  c.record_samples = 3000;
  c.discard_samples = 1000;
  c.pause_samples = 500;
  c.threads = 1;
  const auto one = run_frf_campaign(rig, c);
  c.threads = 3;
  std::vector<int> order;
  const auto three = run_frf_campaign(rig, c, [&](const FrfPoint& p, int, int) { order.push_back(p.index); });
  ASSERT_EQ(one.points.size(), three.points.size());
  EXPECT_EQ(order, (std::vector<int>{0, 1, 2}));
  for (size_t k = 0; k < one.points.size(); ++k) EXPECT_EQ(one.points[k].G, three.points[k].G);
  EXPECT_EQ(one.ticks, 3 * (4 * 3000 + 3 * 500));
}

TEST(FrfCampaign, RefusesBadParametersBeforeRunning) {
  const SimRig rig = paper_rig();
  auto pointer = [&](FrfCampaignConfig c) {
    try {
      run_frf_campaign(rig, c);
    } catch (const ConfigError& e) {
      return e.field();
    }
    return std::string("accepted");
  };
  FrfCampaignConfig c;
  c.frequencies_hz = {10.0, 5000.0};
  EXPECT_EQ(pointer(c), "/frequencies_hz/1");
  c.frequencies_hz = {10.0};
  c.record_samples = 2000;
  EXPECT_EQ(pointer(c), "/record_samples");
  c.record_samples = 11000;
  c.amplitude_A = 5.0;
  EXPECT_EQ(pointer(c), "/amplitude_A");
}

TEST(FrfCampaign, AbortStopsBetweenPoints) {
  const SimRig rig = paper_rig();
  FrfCampaignConfig c;
  c.frequencies_hz = frequency_grid_for_test();
  c.record_samples = 2000;
  c.discard_samples = 500;
  c.threads = 1;
  c.lanes = 1;  // one rig per point: abort between points
  std::atomic<bool> abort{false};
  int seen = 0;
  EXPECT_THROW(run_frf_campaign(rig, c, [&](const FrfPoint&, int, int) { if (++seen == 2) abort = true; }, &abort),
               CampaignAborted);
  EXPECT_GE(seen, 2);
  EXPECT_LT(seen, static_cast<int>(c.frequencies_hz.size()));
}

TEST(FrfCampaign, AbortStopsBetweenBatchesOfPoints) {
  const SimRig rig = paper_rig();
  FrfCampaignConfig c;
  c.frequencies_hz = ident::frequency_grid(2, 600, 20, ident::Spacing::kLog);
  c.record_samples = 2000;
  c.discard_samples = 500;
  c.threads = 1;
  c.lanes = 4;
  std::atomic<bool> abort{false};
  int seen = 0;
  EXPECT_THROW(run_frf_campaign(rig, c, [&](const FrfPoint&, int, int) { if (++seen == 2) abort = true; }, &abort),
               CampaignAborted);
  EXPECT_GE(seen, 4);  // the first batch is handed out whole
  EXPECT_LT(seen, 20);
}

// A multisine measures many bins per record; on a noise-free rig with the
// transients decayed it is as exact as the stepped sine.
TEST(FrfCampaign, MultisineIsExactOnItsBins) {
  const SimRig rig = paper_rig();
  FrfCampaignConfig c;
  c.method = FrfCampaignConfig::Method::kMultisine;
  c.record_samples = 40000;
  c.discard_samples = 30000;  // window 10,000 samples: bins of 1 Hz
  c.pause_samples = 0;
  c.multisine_records = 2;
  c.frequencies_hz = {2.0, 30.0, 75.0, 200.0, 377.0, 600.0};
  const auto res = run_frf_campaign(rig, c);
  ASSERT_EQ(res.points.size(), 6u);
  const io::SimBackend backend(rig.backend);
  for (const auto& p : res.points) {
    const auto exact = exact_frf(backend, {p.frequency_hz});
    EXPECT_LT(rel_error(p.G, exact[0]), 1e-6) << p.frequency_hz;
  }
}


void expect_same_point(const FrfPoint& a, const FrfPoint& b) {
  EXPECT_EQ(a.index, b.index);
  EXPECT_EQ(a.frequency_hz, b.frequency_hz);
  EXPECT_EQ(a.G, b.G) << "point " << a.index;
  EXPECT_EQ(a.coherence, b.coherence) << "point " << a.index;
  EXPECT_EQ(a.std_error, b.std_error) << "point " << a.index;
  EXPECT_EQ(a.max_abs_y_m, b.max_abs_y_m) << "point " << a.index;
  EXPECT_EQ(a.ticks, b.ticks) << "point " << a.index;
}

// A resumed campaign (skip_points: what an interrupted run committed)
// measures only the other points, each from its own seeded restart, so they
// are bit for bit those of the uninterrupted campaign -- with noise, on any
// thread count -- and progress counts the kept points as done.
TEST(FrfCampaign, SkippedPointsAreNotMeasuredAndTheOthersAreUnchanged) {
  const SimRig rig = paper_rig(0.5e-6);
  FrfCampaignConfig c;
  c.frequencies_hz = frequency_grid_for_test();
  c.record_samples = 3000;
  c.discard_samples = 1000;
  c.pause_samples = 500;
  c.threads = 2;
  const auto full = run_frf_campaign(rig, c);
  c.skip_points = {0, 1, 4};
  std::vector<std::pair<int, int>> progress;  // (index, done)
  const auto rest = run_frf_campaign(rig, c, [&](const FrfPoint& p, int done, int total) {
    progress.emplace_back(p.index, done);
    EXPECT_EQ(total, 6);
  });
  ASSERT_EQ(rest.points.size(), 3u);
  EXPECT_EQ(progress, (std::vector<std::pair<int, int>>{{2, 4}, {3, 5}, {5, 6}}));
  const int kept[] = {2, 3, 5};
  for (size_t k = 0; k < 3; ++k) expect_same_point(rest.points[k], full.points[static_cast<size_t>(kept[k])]);
  EXPECT_EQ(rest.ticks, full.ticks / 2);  // the same ticks per point
  c.skip_points = {0, 1, 2, 3, 4, 5};
  EXPECT_TRUE(run_frf_campaign(rig, c).points.empty());
}

TEST(FrfCampaign, SkippedMultisineRecordsAreNotMeasuredAgain) {
  const SimRig rig = paper_rig(0.5e-6);
  FrfCampaignConfig c;
  c.method = FrfCampaignConfig::Method::kMultisine;
  c.record_samples = 3000;
  c.discard_samples = 1000;
  c.pause_samples = 0;
  c.multisine_records = 2;  // points 0, 2, 4 in record 0; 1, 3, 5 in record 1
  c.frequencies_hz = {5.0, 30.0, 75.0, 200.0, 377.0, 600.0};
  const auto full = run_frf_campaign(rig, c);
  ASSERT_EQ(full.points.size(), 6u);
  c.skip_points = {0, 2, 4, 1};  // record 0 whole, record 1 in part: measured again, point 1 dropped
  const auto rest = run_frf_campaign(rig, c);
  ASSERT_EQ(rest.points.size(), 2u);
  expect_same_point(rest.points[0], full.points[3]);
  expect_same_point(rest.points[1], full.points[5]);
}

TEST(FrfCampaign, RefusesSkipPointsOutsideTheCampaign) {
  const SimRig rig = paper_rig();
  FrfCampaignConfig c;
  c.frequencies_hz = {10.0, 20.0};
  c.record_samples = 2000;
  c.discard_samples = 500;
  for (const auto& [skip, field] : std::vector<std::pair<std::vector<int>, std::string>>{
           {{2}, "/skip_points/0"}, {{-1}, "/skip_points/0"}, {{1, 1}, "/skip_points/1"}}) {
    c.skip_points = skip;
    try {
      run_frf_campaign(rig, c);
      ADD_FAILURE() << "accepted " << field;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), field);
    }
  }
}

}  // namespace
}  // namespace amb::campaign
