// The run-up request (schema runup_request) as a typed job. It is decoded and
// validated once, where it enters (the CLI's `amb runup`, the daemon's POST
// /api/v1/runs): the schema, the cross-field checks, and the plan
// (campaign::plan_runup, the one validation of the configuration). What runs
// later -- on a campaign worker, or on the live rig's driver -- takes the job
// as it is and checks nothing again.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "app/codec/runs.hpp"
#include "numerics/campaign/rig_session.hpp"
#include "numerics/campaign/runup.hpp"

namespace amb::codec {

struct RunupJob {
  campaign::RunupPlan plan;
  bool live = false;                     ///< on the daemon's rig (RunContext::rig), as it is
  model::RotorDescription rotor;          ///< the simulated rig's rotor (simulated only)
  std::vector<model::Unbalance> unbalance;  ///< placed on the simulated rig (nodes of its mesh, split at
                                            ///< each listed position off the rotor's own nodes; position_m set)
  std::vector<double> table3_at_rpm;     ///< Table 3 read at these speeds; empty: at this run's own resonances
  std::optional<campaign::SimRig> rig;   ///< the private simulated rig, unbalance placed; none when live
};

/// Decodes and validates a runup_request. `rig`, when given, is the simulated
/// rig to use instead of the one the request describes (the paper study's
/// per-controller rigs). Throws ConfigError with a pointer into the request.
RunupJob runup_job_from_json(const nlohmann::json& request, std::optional<campaign::SimRig> rig = std::nullopt);

/// Runs the job and encodes the result. Live jobs need ctx.rig. With
/// `baseline_rpm`, Table 3 is read at those speeds (the PID run's
/// resonances) rather than at table3_at_rpm or this run's own.
nlohmann::json run_runup_job(const RunupJob& job, const RunContext& ctx,
                             const std::vector<double>* baseline_rpm = nullptr);

/// The registry's entry: runup_job_from_json now, run_runup_job when run.
PreparedRun prepare_runup(const nlohmann::json& request);

/// One tracking row / the whole result, in micrometres and degrees.
nlohmann::json runup_row_json(const campaign::RunupRow& row);
nlohmann::json runup_result_json(const campaign::RunupResult& r);

}  // namespace amb::codec
