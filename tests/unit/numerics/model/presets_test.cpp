// The paper-rig preset against the paper's Table 1 (impulse test: 75, 251,
// 376, 611 Hz, free-free bending modes 1-4).
#include <gtest/gtest.h>

#include <cmath>

#include "rt/core/error.hpp"
#include "numerics/model/fem.hpp"
#include "numerics/model/presets.hpp"
#include "numerics/model/updating.hpp"

using namespace amb::model;

// Issue requirement: within 5% of the impulse test after updating.
TEST(PaperRig, UpdatedFreeFreeFrequenciesMatchTable1Within5Percent) {
  const auto f = bending_frequencies_hz(assemble(paper_rig()), Boundary::kFreeFree, 4);
  const auto test = paper_impulse_test();
  ASSERT_EQ(f.size(), 4u);
  for (size_t j = 0; j < 4; ++j) EXPECT_NEAR(f[j] / test[j].freq_hz, 1.0, 0.05) << "mode " << j + 1;
}

// The stored preset is what updating the nominal model produces: re-run it.
// Four parameters for four frequencies, so the fit is exact up to the solver
// tolerance; 1e-4 relative on the parameters covers the finite-difference
// Jacobian's noise (step 1e-7 in log space) without hiding a changed model.
TEST(PaperRig, PresetIsTheResultOfUpdatingTheNominalModel) {
  const auto res = update_model(paper_rig_nominal(), paper_update_parameters(), paper_impulse_test());
  RotorDescription stored = paper_rig();
  for (size_t k = 0; k < res.paths.size(); ++k)
    EXPECT_NEAR(res.values[k] / parameter_ref(stored, res.paths[k]), 1.0, 1e-4) << res.paths[k];
  for (const auto& m : res.modes) EXPECT_LT(std::abs(m.updated_error_pct), 0.5) << m.mode;
  EXPECT_LT(res.final_cost, 1e-3 * res.initial_cost);
}

TEST(PaperRig, NominalModelIsMeasurablyOffBeforeUpdating) {
  const auto f = bending_frequencies_hz(assemble(paper_rig_nominal()), Boundary::kFreeFree, 4);
  double worst = 0;
  const auto test = paper_impulse_test();
  for (size_t j = 0; j < 4; ++j) worst = std::max(worst, std::abs(f[j] / test[j].freq_hz - 1.0));
  EXPECT_GT(worst, 0.03);
}

TEST(PaperRig, GeometryAsThePaperStates) {
  const auto r = paper_rig();
  EXPECT_DOUBLE_EQ(r.length_m(), 0.600);
  EXPECT_DOUBLE_EQ(r.sections.at(0).outer_diameter_m, 0.010);
  EXPECT_EQ(r.disks.size(), 1u);
  EXPECT_EQ(r.sleeves.size(), 2u);
  EXPECT_EQ(r.ambs.size(), 2u);
  ASSERT_TRUE(r.coupling.has_value());
  for (const auto& a : r.ambs) EXPECT_NE(a.actuator_position_m, a.sensor_position_m);  // non-collocated
  EXPECT_NEAR(r.disks[0].position_m, 0.5 * (r.ambs[0].actuator_position_m + r.ambs[1].actuator_position_m), 1e-12);
}

// Updating with more frequencies than parameters gives standard errors, and
// an unknown parameter path is refused with the field named.
TEST(Updating, OverdeterminedFitReportsStandardErrorsAndBadPathsAreRefused) {
  const std::vector<UpdateParameter> two = {{"/disks/0/mass_kg", 0.1, 2.0},
                                            {"/sleeves/0/effective_diameter_m", 0.010, 0.03}};
  const auto res = update_model(paper_rig_nominal(), two, paper_impulse_test());
  EXPECT_EQ(res.std_errors.size(), 2u);
  EXPECT_LT(res.final_cost, res.initial_cost);
  try {
    update_model(paper_rig_nominal(), {{"/disks/0/colour", 0, 0}}, paper_impulse_test());
    FAIL() << "expected ConfigError";
  } catch (const amb::ConfigError& e) {
    EXPECT_EQ(e.field(), "/parameters/0/path");
  }
}
