// Sweep samples in SQLite (migrations/0005_sweep_samples.sql): one row per
// (run, sample index), inserted idempotently -- the Slurm executor imports
// result files that a resubmitted task may have rewritten, and a restarted
// import reads them again; neither may duplicate a row.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <vector>

#include "daemon/storage/database.hpp"

namespace amb::daemon {

/// Stores a sweep row (app/codec/sweep.hpp: sample_index, seed, parameters,
/// figures | error, zone, stable) unless the run has that sample already.
/// Returns whether it was new. Its own transaction.
bool insert_sweep_sample(Database& db, std::int64_t run_id, const nlohmann::json& row);

std::int64_t sweep_sample_count(Database& db, std::int64_t run_id);

/// The run's rows as stored, by sample index.
std::vector<nlohmann::json> sweep_samples(Database& db, std::int64_t run_id);

}  // namespace amb::daemon
