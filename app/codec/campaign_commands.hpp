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

#include <chrono>
#include <nlohmann/json.hpp>

#include "numerics/campaign/rig_session.hpp"
#include "app/codec/design_commands.hpp"
#include "app/codec/runs.hpp"
#include "numerics/model/rotor.hpp"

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

/// The paper rig's truth, the simulated rig's default in ambd (--sim-rig) and
/// in the paper study: kx +12 %, ki -7 %, a 150 us loop delay and 0.5 um sensor
/// noise against the nominal model (docs/PAPER_RIG.md: the deviations a
/// validation must find), as the `rig` object of a campaign request.
nlohmann::json paper_rig_truth_json(int seed = 1);

/// The simulated rig of a request (rotor/preset, rig deviations, controller
/// file or the paper PID). Exposed for tests.
campaign::SimRig request_sim_rig(const nlohmann::json& request);

// --- shared by the campaign codecs (campaign_commands.cpp, runup_job.cpp,
// paper_study.cpp) ------------------------------------------------------------

/// The paper rig's hardware around `rotor`, with the truth deviations of the
/// request's `rig` object, running controller `cf` (its PID as the safe
/// controller, its state-space part offered on top).
campaign::SimRig simulated_rig(const model::RotorDescription& rotor, const nlohmann::json& rig,
                               const design::rotor::Controller& cf);
/// The request's controller (its `controller` file, or the paper PID); throws ConfigError unless it runs at 1e-4 s.
design::rotor::Controller request_controller(const nlohmann::json& request);
/// The rotor of a campaign request; the paper rig when neither rotor nor preset is given.
model::RotorDescription campaign_rotor(const nlohmann::json& request);
/// The truth deviations of a simulated rig, as a result reports them.
nlohmann::json rig_truth_json(const campaign::SimRig& rig);
/// A live campaign runs on the daemon's rig as it is: refuses (ConfigError)
/// what only a private simulated rig can honour, and a CLI without a rig.
void check_live(const nlohmann::json& request, const RunContext& ctx);
double seconds_since(std::chrono::steady_clock::time_point t0);

}  // namespace amb::codec
