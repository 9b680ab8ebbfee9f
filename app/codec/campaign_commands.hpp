// The campaigns, JSON in and JSON out (schemas frf_request, validation_request,
// runup_request, step_test_request, paper_request): the CLI's `amb frf`,
// `amb validate`, `amb runup`, `amb step-test`, `amb paper` and the daemon's
// runs of the same kinds (app/codec/runs.hpp) call these.
//
// The simulated rig of a campaign is the paper rig's hardware
// (paper_rig_sim_config) around the requested rotor, with the "truth"
// deviations of `rig` (kx/ki scales, delay, amplifier bandwidth, noise): the
// lab's real rig differs from its nominal model, and validation is how you
// find out by how much.
#pragma once

#include <nlohmann/json.hpp>

#include "numerics/campaign/rig_session.hpp"
#include "app/codec/runs.hpp"

namespace amb::codec {

nlohmann::json run_frf(const nlohmann::json& request, const RunContext& ctx);
nlohmann::json run_validation(const nlohmann::json& request, const RunContext& ctx);
nlohmann::json run_runup(const nlohmann::json& request, const RunContext& ctx);
nlohmann::json run_step_test(const nlohmann::json& request, const RunContext& ctx);
/// The paper end to end: model, PID, FRF campaign on the (different) rig,
/// validation, LQG1 and LQG2 from the validated model, step tests, three
/// run-ups, Table 3 with ratios to PID.
nlohmann::json run_paper(const nlohmann::json& request, const RunContext& ctx);

/// Table 3 comparison as CSV (one line per controller and plane).
std::string table3_csv(const nlohmann::json& paper_result);

/// The simulated rig of a request (rotor/preset, rig deviations, controller
/// file or the paper PID). Exposed for tests.
campaign::SimRig request_sim_rig(const nlohmann::json& request);

}  // namespace amb::codec
