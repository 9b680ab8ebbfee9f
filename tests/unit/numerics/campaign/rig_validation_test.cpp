// Model validation on a simulated rig whose truth differs from the nominal
// model: kx 12 % above, ki 7 % below, a 150 us loop delay (nominal 100 us),
// sensor noise. The bounds: kx and ki within 2 %, the delay within
// 5 us, the fitted FRF error at least ten times below the nominal one.
#include "numerics/campaign/rig_validation.hpp"

#include <gtest/gtest.h>

#include <cstdio>

#include "numerics/campaign/frf_campaign.hpp"
#include "numerics/design/rotor/controller.hpp"
#include "numerics/design/rotor/rotor_plant.hpp"
#include "numerics/ident/excitation.hpp"
#include "numerics/model/presets.hpp"
#include "app/codec/rig_command.hpp"

namespace amb::campaign {
namespace {

TEST(RigValidation, RecoversKxKiAndDelayFromAMeasuredFrf) {
  SimRig truth;
  truth.backend = codec::paper_rig_sim_config(model::paper_rig(), 0.5e-6, 11);  // 0.5 um rms sensor noise
  truth.backend.plant.max_speed_rpm = 25;
  truth.backend.chain.kx_scale = 1.12;
  truth.backend.chain.ki_scale = 0.93;
  truth.backend.chain.delay_s = 150e-6;
  design::rotor::Controller pid;
  pid.kind = "pid";
  pid.pid = design::rotor::paper_rig_pid();
  truth.safe_controller = [pid] { return design::rotor::rt_controller(pid, 1); };

  FrfCampaignConfig c;
  c.frequencies_hz = ident::frequency_grid(0.9, 721, 40, ident::Spacing::kLog);
  const auto measured = run_frf_campaign(truth, c);

  io::SimBackendConfig nominal = codec::paper_rig_sim_config(model::paper_rig());
  const auto v = validate_rig_model(nominal, to_frf_data(measured.points));
  std::printf("fit: %s, %d evaluations; plain RMS error before %.2f dB %.2f deg, after %.3f dB %.3f deg; "
              "weighted before %.2f dB %.2f deg, after %.3f dB %.3f deg\n",
              v.fit.solver_status.c_str(), v.fit.evaluations, v.fit.error_before.rms_db, v.fit.error_before.rms_deg,
              v.fit.error_after.rms_db, v.fit.error_after.rms_deg, v.fit.weighted_before.rms_db,
              v.fit.weighted_before.rms_deg, v.fit.weighted_after.rms_db, v.fit.weighted_after.rms_deg);
  for (size_t i = 0; i < v.fit.names.size(); ++i)
    std::printf("  %s: %.6g -> %.6g +- %.2g\n", v.fit.names[i].c_str(), v.fit.initial[i], v.fit.fitted[i], v.fit.ci95[i]);
  const auto nom = rig_parameters(nominal);
  for (size_t b = 0; b < 2; ++b) {
    EXPECT_NEAR(v.fitted.kx_n_m[b] / nom.kx_n_m[b], 1.12, 0.02 * 1.12) << "AMB " << b;
    EXPECT_NEAR(v.fitted.ki_n_a[b] / nom.ki_n_a[b], 0.93, 0.02 * 0.93) << "AMB " << b;
  }
  EXPECT_NEAR(v.fitted.delay_s, 150e-6, 5e-6);
  // Ten times smaller in the weighted error (noise-resolved units); the plain
  // RMS after the fit is the noise floor of the low-coherence points.
  EXPECT_LT(v.fit.weighted_after.rms_db * 10, v.fit.weighted_before.rms_db);
  EXPECT_LT(v.fit.weighted_after.rms_deg * 10, v.fit.weighted_before.rms_deg);
  EXPECT_LT(v.fit.error_after.rms_db, v.fit.error_before.rms_db);
}

}  // namespace
}  // namespace amb::campaign
