// The campaigns' typed configurations read from their JSON requests (whose
// schemas have been checked), and the checks across fields that a schema
// cannot express.
//
// The checks run once, where a request enters -- ambd's POST /api/v1/runs
// through RunKind::check -- so a run that cannot work is refused with 422
// before it is queued rather than failing later on the worker. A conflict
// between two fields names the one the client sent: a run-up with max_rpm
// 800 conflicts with the default low speed (900 rpm, Table 3's low-speed
// row), and the pointer is /max_rpm, not /low_speed_rpm, which the client
// never wrote; the message says which default took part.
//
// Pointers are relative to the request (ambd prefixes /params).
#pragma once

#include <nlohmann/json.hpp>

#include "numerics/campaign/frf_campaign.hpp"
#include "numerics/campaign/runup.hpp"
#include "numerics/campaign/step_test.hpp"

namespace amb::codec {

/// frequencies (grid) or frequencies_hz (list), records, method, seed.
/// Grid errors point into /frequencies.
campaign::FrfCampaignConfig frf_config(const nlohmann::json& request);
/// max_rpm defaults to the largest speed step when only steps are given;
/// op_max_rpm to max_rpm, op_min_rpm to 0.8 op_max_rpm.
campaign::RunupConfig runup_config(const nlohmann::json& request);
/// resonance_hz only when the request gives it (the command derives the
/// default from the rotor).
campaign::StepTestConfig step_test_config(const nlohmann::json& request);

/// Grid start below stop and below Nyquist, a grid or a list (not both), the
/// record longer than its discarded part, then campaign::validate.
void check_frf_request(const nlohmann::json& request);
/// max_rpm above the low-speed row's speed, table3_at_rpm within (0,
/// max_rpm], the API 684 operating range ascending, then the plan
/// (campaign::plan_runup validates the configuration).
campaign::RunupPlan checked_runup_plan(const nlohmann::json& request);
/// checked_runup_plan, for what only needs the verdict.
void check_runup_request(const nlohmann::json& request);
/// The record (duration_s) covers the step (t_on_s) and the plateau window
/// after it, then campaign::validate.
void check_step_test_request(const nlohmann::json& request);
/// Something to fit, and a measured FRF to fit it to.
void check_validation_request(const nlohmann::json& request);
/// The frf / runup / step overrides, each checked as its own request
/// (pointers under /frf, /runup, /step).
void check_paper_request(const nlohmann::json& request);

}  // namespace amb::codec
