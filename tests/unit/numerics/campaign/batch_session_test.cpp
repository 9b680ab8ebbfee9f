// The batched FRF campaign (BatchSession on the modal plant) against the
// dense single-experiment path (RigSession on LinearPlant, lanes = 1), which
// is the reference: the path the campaigns ran before batching, and the
// live rig's engine.
//
// Tolerance 1e-10 relative on every FRF estimate (the bound). What
// separates the two paths is rounding: the modal plant agrees with the dense
// one to ~5e-14 of the signal (rt/plant/modal_plant_test.cpp), the sine fit
// and G = Y U^+ are well conditioned, so the estimates agree to ~1e-12
// (printed). The noise is the same draw in both (same seeds, same order).
#include <gtest/gtest.h>

#include <cstdio>

#include "app/codec/rig_command.hpp"
#include "numerics/campaign/batch_session.hpp"
#include "numerics/campaign/frf_campaign.hpp"
#include "numerics/design/rotor/controller.hpp"
#include "numerics/design/rotor/rotor_plant.hpp"
#include "numerics/ident/excitation.hpp"
#include "numerics/model/presets.hpp"
#include "rt/core/error.hpp"

namespace amb::campaign {
namespace {

SimRig paper_rig(double noise_rms_m) {
  SimRig r;
  r.backend = codec::paper_rig_sim_config(model::paper_rig(), noise_rms_m, 7);
  r.backend.plant.max_speed_rpm = 25;
  r.backend.chain.kx_scale = 1.12;  // the validation rig's truth
  r.backend.chain.ki_scale = 0.93;
  design::rotor::Controller pid;
  pid.kind = "pid";
  pid.ts_s = 1e-4;
  pid.pid = design::rotor::paper_rig_pid();
  r.safe_controller = [pid] { return design::rotor::rt_controller(pid, 1); };
  return r;
}

FrfCampaignConfig campaign(int points) {
  FrfCampaignConfig c;
  c.frequencies_hz = ident::frequency_grid(0.9, 721, points, ident::Spacing::kLog);
  c.threads = 2;
  return c;
}

double rel(const CMat& a, const CMat& b) { return (a - b).norm() / b.norm(); }
double rel(const Mat& a, const Mat& b) { return (a - b).norm() / b.norm(); }

struct Worst {
  double G = 0, U = 0, Y = 0, coherence = 0, std_error = 0, max_y = 0;
};

Worst compare(const FrfCampaignResult& a, const FrfCampaignResult& ref) {
  EXPECT_EQ(a.points.size(), ref.points.size());
  EXPECT_EQ(a.ticks, ref.ticks);
  Worst w;
  for (size_t k = 0; k < std::min(a.points.size(), ref.points.size()); ++k) {
    const FrfPoint &p = a.points[k], &r = ref.points[k];
    EXPECT_EQ(p.index, r.index);
    EXPECT_EQ(p.frequency_hz, r.frequency_hz);
    w.G = std::max(w.G, rel(p.G, r.G));
    w.U = std::max(w.U, rel(p.U, r.U));
    w.Y = std::max(w.Y, rel(p.Y, r.Y));
    w.coherence = std::max(w.coherence, rel(p.coherence, r.coherence));
    w.std_error = std::max(w.std_error, rel(p.std_error, r.std_error));
    w.max_y = std::max(w.max_y, std::abs(p.max_abs_y_m - r.max_abs_y_m) / r.max_abs_y_m);
  }
  std::printf("  worst relative difference: G %.2e, U %.2e, Y %.2e, coherence %.2e, std error %.2e, max |y| %.2e\n",
              w.G, w.U, w.Y, w.coherence, w.std_error, w.max_y);
  return w;
}

void expect_within(const Worst& w, double tol) {
  EXPECT_LT(w.G, tol);
  EXPECT_LT(w.U, tol);
  EXPECT_LT(w.Y, tol);
  EXPECT_LT(w.coherence, tol);
  EXPECT_LT(w.std_error, tol);
  EXPECT_LT(w.max_y, tol);
}

TEST(BatchedFrf, EstimatesMatchTheDenseSingleExperimentPath) {
  const SimRig rig = paper_rig(0.5e-6);
  ASSERT_TRUE(BatchSession::supports(rig));
  FrfCampaignConfig c = campaign(19);  // 0.9 .. 721 Hz, through the resonances
  c.lanes = 1;
  const auto dense = run_frf_campaign(rig, c);
  c.lanes = 0;  // auto: 8 lanes, groups of 8, 8, 3
  const auto batched = run_frf_campaign(rig, c);
  expect_within(compare(batched, dense), 1e-10);
}

TEST(BatchedFrf, BothKernelsMatchAndTheLaneCountDoesNotChangeTheNumbers) {
  const SimRig rig = paper_rig(0.5e-6);
  FrfCampaignConfig c = campaign(6);
  c.record_samples = 5000;
  c.discard_samples = 1000;
  c.pause_samples = 1000;
  c.lanes = 1;
  const auto dense = run_frf_campaign(rig, c);
  c.lanes = 6;
  c.isa = plant::KernelIsa::kGeneric;
  const auto generic = run_frf_campaign(rig, c);
  expect_within(compare(generic, dense), 1e-10);
  if (plant::cpu_has_avx2_fma()) {
    c.isa = plant::KernelIsa::kAvx2;
    const auto avx2 = run_frf_campaign(rig, c);
    expect_within(compare(avx2, dense), 1e-10);
    expect_within(compare(avx2, generic), 1e-10);
  }
  // Each lane's arithmetic is its own: 6 lanes or groups of 4 and 2 give the same bits.
  c.isa = plant::KernelIsa::kAuto;
  c.lanes = 6;
  const auto six = run_frf_campaign(rig, c);
  c.lanes = 4;
  const auto four = run_frf_campaign(rig, c);
  for (size_t k = 0; k < six.points.size(); ++k) EXPECT_EQ(six.points[k].G, four.points[k].G) << k;
}

TEST(BatchedFrf, FallsBackToOneRigPerPointWhereTheBatchCannotPlayTheRig) {
  SimRig rig = paper_rig(0.0);
  rig.backend.touchdown_gap_m = 0.4e-3;
  std::string why;
  EXPECT_FALSE(BatchSession::supports(rig, &why));
  EXPECT_NE(why.find("touchdown"), std::string::npos);
  FrfCampaignConfig c = campaign(2);
  c.record_samples = 3000;
  c.discard_samples = 1000;
  const auto r = run_frf_campaign(rig, c);  // the dense path, no throw
  EXPECT_EQ(r.points.size(), 2u);
}

}  // namespace
}  // namespace amb::campaign
