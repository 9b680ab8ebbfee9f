// Calibration to operating data on the paper rig: what the fit recovers, what
// it says it cannot determine, and its standard errors against closed forms.
#include <gtest/gtest.h>

#include <cmath>

#include "numerics/calibration/calibration.hpp"
#include "numerics/design/interconnect.hpp"
#include "numerics/model/presets.hpp"
#include "numerics/model/updating.hpp"
#include "rt/core/error.hpp"

namespace amb::calibration {
namespace {

// The truth of the must-show: AMB 2's sensor 15 mm further inboard than the
// preset says (455 -> 440 mm), i.e. the lab mounted it elsewhere.
constexpr double kNominalSensor = 0.455, kTrueSensor = 0.440;

std::vector<Measurement> measured_criticals(double sensor_m) {
  auto rig = model::paper_rig();
  rig.ambs[1].sensor_position_m = sensor_m;
  // The "measurement": PID-stabilised forward critical speeds of the truth,
  // on a grid 8x finer than the fit's (25 vs 200 rpm) so the fit does not
  // see its own discretisation.
  std::vector<double> rpm;
  for (double s = 0; s <= 9000; s += 25) rpm.push_back(s);
  const auto c = design::rotor::closed_loop_campbell(model::assemble(rig), design::rotor::paper_rig_loop(),
                                                     design::rotor::paper_rig_pid(), rpm, 8);
  std::vector<Measurement> ms;
  for (const auto& cs : c.critical_speeds)
    if (cs.whirl == model::Whirl::kForward) {
      Measurement m;
      m.what = CriticalSpeed{static_cast<int>(ms.size()) + 1, model::Whirl::kForward, cs.speed_rpm};
      m.sigma = 10.0;  // rpm: a run-up's peak speed is good to about this
      m.field = "/measurements/" + std::to_string(ms.size());
      ms.push_back(m);
    }
  return ms;
}

// Must-show (issue 19): the offset recovered within 2 mm from the critical
// speeds alone. The truth is known by construction (15 mm), not by the fit.
TEST(Calibration, RecoversAHiddenSensorOffsetFromClosedLoopCriticalSpeedsWithin2mm) {
  const auto ms = measured_criticals(kTrueSensor);
  ASSERT_EQ(ms.size(), 3u);
  const auto res = calibrate(model::paper_rig(), {{"/ambs/1/sensor_position_m", 0.42, 0.46, Scale::kAuto}}, ms);
  ASSERT_EQ(res.parameters.size(), 1u);
  const auto& p = res.parameters[0];
  EXPECT_FALSE(p.log_scale);  // a position: linear
  EXPECT_DOUBLE_EQ(p.initial, kNominalSensor);
  EXPECT_NEAR(p.value, kTrueSensor, 2e-3);
  EXPECT_TRUE(p.determined);
  ASSERT_TRUE(p.std_error && p.ci95_low && p.ci95_high);
  EXPECT_LE(*p.ci95_low, p.value);
  EXPECT_GE(*p.ci95_high, p.value);
  EXPECT_EQ(res.variance_source, "residuals");  // 3 residuals, 1 parameter
  EXPECT_TRUE(res.undetermined.empty());
  for (const auto& row : res.predictions) EXPECT_NEAR(row.fitted, row.measured, 10.0) << row.field;
  std::printf("%d iterations, %s\n", res.iterations, res.solver_status.c_str());
  ASSERT_TRUE(p.std_error_stated);
  // The stated 10 rpm per critical speed bound the offset to well under the 2 mm asked.
  EXPECT_LT(1.96 * *p.std_error_stated, 2e-3);
  std::printf("recovered %.4f mm (truth %.1f), sigma %.2e mm (from the residuals, s^2 %.2e), %.4f mm (from the "
              "stated 10 rpm), ci95 [%.4f, %.4f] mm, %d evaluations\n",
              p.value * 1e3, kTrueSensor * 1e3, *p.std_error * 1e3, res.variance_factor,
              *p.std_error_stated * 1e3, *p.ci95_low * 1e3, *p.ci95_high * 1e3, res.evaluations);
}

// The other operating-data kinds recover the same hidden offset. The truth's
// FRF entries (the PID-stabilised plant, AMB 2 x -> AMB 2 x, 60-120 Hz around
// the bending and bearing modes) and its run-up amplitude ratios (AMB 2 over
// the disk at 4000 and 5000 rpm, unbalance at the disk) are computed on the
// truth rotor; the fit starts from the preset. 2 mm as the must-show.
TEST(Calibration, FrfEntriesAndAmplitudeRatiosRecoverTheOffsetToo) {
  auto truth = model::paper_rig();
  truth.ambs[1].sensor_position_m = kTrueSensor;
  const auto m = model::assemble(truth);
  std::vector<Measurement> frf, ratios;
  const DiscreteStateSpace p = design::rotor::plant_at_speed(m, design::rotor::paper_rig_loop(), 0.0);
  for (double hz : {60.0, 80.0, 100.0, 120.0}) {
    Measurement x;
    FrfEntry e{hz, 2, 2, {}, FrfTransfer::kPlant, 0.0};
    // Truth by the predictor's own rule (loop channel 2 = B x = design index 1).
    e.value = design::frequency_response(p, Vec::Constant(1, 2 * kPi * hz)).front()(1, 1);
    x.what = e;
    x.field = "/measurements/" + std::to_string(frf.size());
    frf.push_back(x);
  }
  for (double rpm : {4000.0, 5000.0}) {
    const auto u = design::rotor::closed_loop_unbalance_response(m, design::rotor::paper_rig_loop(),
                                                                 design::rotor::paper_rig_pid(), {rpm},
                                                                 {{m.disk_nodes[0], 1e-5, 0}}, m.monitor_nodes);
    Measurement x;
    x.what = AmplitudeRatio{rpm, 2, 1, u.response[0][2].major_m / u.response[0][1].major_m, {}};
    x.field = "/measurements/" + std::to_string(ratios.size());
    ratios.push_back(x);
  }
  for (const auto* ms : {&frf, &ratios}) {
    const auto res = calibrate(model::paper_rig(), {{"/ambs/1/sensor_position_m", 0.42, 0.46, Scale::kAuto}}, *ms);
    EXPECT_NEAR(res.parameters[0].value, kTrueSensor, 2e-3) << res.predictions[0].kind;
    EXPECT_TRUE(res.parameters[0].determined);
  }
}

Measurement natural(int mode, double hz, std::optional<double> sigma = {}) {
  Measurement m;
  m.what = NaturalFrequency{mode, hz};
  m.sigma = sigma;
  m.field = "/measurements/" + std::to_string(mode - 1);
  return m;
}

// Free-free, every stiffness of the shaft is proportional to E (shear modulus
// E / 2(1 + nu) too), so every natural frequency is f0 sqrt(E / E0): one
// frequency with standard deviation s determines E with sigma_E = 2 E s / f
// exactly (dE / E = 2 df / f). The fit is through the full rotor path; 1e-4
// relative covers the central-difference Jacobian (step 1e-4 of the bounds' span).
TEST(Calibration, StandardErrorFromAStatedSigmaMatchesTheClosedForm) {
  const auto rig = model::paper_rig();
  const double f1 = model::bending_frequencies_hz(model::assemble(rig), model::Boundary::kFreeFree, 1).at(0);
  const double measured = 1.02 * f1, s = 0.5;  // +2 %: E must rise by 1.02^2
  const auto res = calibrate(rig, {{"/materials/0/youngs_modulus_pa", {}, {}, Scale::kAuto}}, {natural(1, measured, s)});
  const auto& p = res.parameters.at(0);
  EXPECT_TRUE(p.log_scale);
  EXPECT_NEAR(p.value / (2.1e11 * 1.02 * 1.02), 1.0, 1e-6);
  EXPECT_EQ(res.variance_source, "stated sigmas");
  ASSERT_TRUE(p.std_error);
  EXPECT_NEAR(*p.std_error / (2 * p.value * s / measured), 1.0, 1e-4);
  // 95 %: the normal quantile, as an interval in log space.
  EXPECT_NEAR(*p.ci95_high / p.value, std::exp(1.959963984540054 * 2 * s / measured), 1e-6);
}

// A bare shaft (disks, sleeves and point masses removed): every stiffness is
// proportional to E and every mass and rotary inertia to rho, so free-free
// f = f0 sqrt(E rho0 / (E0 rho)) exactly, and one frequency cannot separate
// them. Both are reported undetermined, with the combination ln E + ln rho:
// equal bound spans (x 1/2 .. x 2), so components (1, 1) / sqrt 2 in the
// scaled coordinates (1e-4: the finite-difference Jacobian's error).
TEST(Calibration, TwoParametersOneCombinationIsReportedUndetermined) {
  auto shaft = model::paper_rig();
  shaft.disks.clear();
  shaft.sleeves.clear();
  shaft.point_masses.clear();
  const auto res = calibrate(shaft,
                             {{"/materials/0/youngs_modulus_pa", {}, {}, Scale::kAuto},
                              {"/materials/0/density_kg_m3", {}, {}, Scale::kAuto}},
                             {natural(1, 1.05 * model::bending_frequencies_hz(model::assemble(shaft),
                                                                              model::Boundary::kFreeFree, 1)[0],
                                      0.5)});
  ASSERT_EQ(res.undetermined.size(), 1u);
  EXPECT_LT(res.undetermined[0].singular_value, 1e-6);
  EXPECT_NEAR(std::abs(res.undetermined[0].components[0]), std::sqrt(0.5), 1e-4);
  EXPECT_NEAR(res.undetermined[0].components[0], res.undetermined[0].components[1], 1e-4);
  for (const auto& p : res.parameters) {
    EXPECT_FALSE(p.determined) << p.path;
    EXPECT_FALSE(p.std_error) << p.path;
  }
  EXPECT_NEAR(res.predictions.at(0).fitted / res.predictions.at(0).measured, 1.0, 1e-6);  // still fitted
}

// A parameter the measurements do not depend on: free-free frequencies do
// not see the coupling. It is undetermined; the sleeve next to it is not.
TEST(Calibration, AParameterTheDataDoNotSeeIsUndetermined) {
  const auto rig = model::paper_rig();
  const auto f = model::bending_frequencies_hz(model::assemble(rig), model::Boundary::kFreeFree, 2);
  const auto res = calibrate(rig,
                             {{"/sleeves/0/effective_diameter_m", {}, {}, Scale::kAuto},
                              {"/coupling/k_translational_n_m", {}, {}, Scale::kAuto}},
                             {natural(1, 1.01 * f[0]), natural(2, 1.01 * f[1])});
  ASSERT_EQ(res.undetermined.size(), 1u);
  EXPECT_TRUE(res.parameters[0].determined);
  EXPECT_FALSE(res.parameters[1].determined);
  EXPECT_NEAR(std::abs(res.undetermined[0].components[1]), 1.0, 1e-9);
}

TEST(Calibration, BadInputNamesTheField) {
  const auto rig = model::paper_rig();
  try {
    calibrate(rig, {{"/ambs/1/sensor_position_m", {}, {}, Scale::kAuto}}, {natural(1, 75)});
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/parameters/0");  // a position needs bounds
  }
  try {
    Measurement m;
    m.what = CriticalSpeed{9, model::Whirl::kForward, 5000};
    m.field = "/measurements/0";
    calibrate(rig, {{"/ambs/1/sensor_position_m", 0.42, 0.46, Scale::kAuto}}, {m});
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "/measurements/0");  // there is no 9th forward critical below 6250 rpm
  }
}

}  // namespace
}  // namespace amb::calibration
