// Runs: the long or rig-time work a client starts and watches (daemon's
// POST /api/v1/runs, the CLI's campaign commands). One registry names every
// kind, its request schema, whether it needs the rig (one rig-time run at a
// time) and the function that does it, JSON in and JSON out.
//
// Why a registry rather than a switch in the daemon: the daemon adds no
// numerics of its own (its storage and transport stay ignorant of what a
// campaign computes), the CLI runs the very same functions, and a new
// campaign kind appears in both by one entry here.
//
// A run function reports as it goes through RunContext, from the thread it
// runs on:
//  - progress(done, total): units of work done (frequency points, seconds of
//    rig time); the caller derives the ETA;
//  - point(row): one committed result row (a frequency point, a speed step,
//    a revolution block); the daemon stores each row in its own transaction
//    so a crash loses at most the point in flight;
//  - abort: polled between points; when set the function stops and throws
//    RunAborted (what was reported through point() stays valid);
//  - rig: the daemon's live rig (a campaign::RigDriver running in real time
//    on the simulated rig or on hardware), for campaigns asked to run "live";
//    null in the CLI, whose campaigns always simulate their own rig.
// Bad parameters throw ConfigError (JSON pointer into the request) before any
// rig time is spent; solver failures throw NumericError. A kind's `check`
// finds what its schema cannot (fields that contradict each other) so the
// daemon can refuse such a request with 422 before queueing it.
#pragma once

#include <atomic>
#include <functional>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "numerics/campaign/rig_driver.hpp"

namespace amb::codec {

struct RunAborted : std::runtime_error {
  RunAborted() : std::runtime_error("run aborted") {}
};

struct RunContext {
  std::function<void(double done, double total)> progress;  ///< may be empty
  std::function<void(const nlohmann::json& row)> point;     ///< may be empty
  const std::atomic<bool>* abort = nullptr;                 ///< may be null
  campaign::RigDriver* rig = nullptr;                       ///< the live rig, may be null
  /// Bulk samples beside the rows (a run-up's full spectra): meta says what
  /// they are, data is stored as a float32 blob. May be empty.
  std::function<void(const nlohmann::json& meta, const std::vector<float>& data)> blob;

  void report(double done, double total) const {
    if (progress) progress(done, total);
  }
  void emit(const nlohmann::json& row) const {
    if (point) point(row);
  }
  void emit_blob(const nlohmann::json& meta, const std::vector<float>& data) const {
    if (blob) blob(meta, data);
  }
  /// Throws RunAborted when abort is set.
  void check_abort() const {
    if (abort != nullptr && abort->load(std::memory_order_relaxed)) throw RunAborted();
  }
};

/// A request decoded and validated: what remains is to run it.
using PreparedRun = std::function<nlohmann::json(const RunContext& ctx)>;

struct RunKind {
  std::string name;         ///< "frf", "runup", "design-lqg", ...
  std::string schema;       ///< request schema name (schema/<schema>.schema.json)
  bool needs_rig = false;   ///< rig-time run: one at a time
  std::string summary;      ///< one line for listings and the OpenAPI document
  /// Decodes and validates a request -- its schema, then the checks across
  /// its fields that a schema cannot express -- and returns the run: the one
  /// validation, where the request enters (the daemon before it queues the
  /// run, answering 422 on ConfigError; the CLI before it runs).
  std::function<PreparedRun(const nlohmann::json& request)> prepare;
  /// The cross-field checks alone (app/codec/campaign_config.hpp); prepare
  /// runs them. May be empty.
  std::function<void(const nlohmann::json& request)> check = {};

  /// prepare(request)(ctx).
  nlohmann::json run(const nlohmann::json& request, const RunContext& ctx) const { return prepare(request)(ctx); }
};

/// Every run kind, in a stable order.
const std::vector<RunKind>& run_kinds();
/// nullptr when unknown.
const RunKind* find_run_kind(std::string_view name);

}  // namespace amb::codec
