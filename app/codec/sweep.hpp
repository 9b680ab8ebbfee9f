// Sweeps: robustness studies (Monte Carlo over model uncertainty) and design
// studies (full or Latin-hypercube grids over weights), JSON in and out
// (request: schema/sweep_request.schema.json).
//
// A sweep is a base study -- a design_request (a controller file to check,
// or the design to redo: design-lqg when it has `lqg`, else design-pid),
// optionally with a run-up and a step test -- and parameters named by JSON
// pointer into it. Before pointers are resolved the base is made explicit:
// a preset becomes its rotor description, each AMB gets its kx_n_m and ki_n_a
// (from its magnet when it has one; the explicit values are what the model
// uses, so the numbers do not change), the loop and an LQG's weights get
// their defaults. So /request/rotor/ambs/0/kx_n_m, /request/loop/
// amplifier_bandwidth_hz, /request/lqg/q_rest or /runup/unbalance_kg_m name a
// number that is there, and a pointer that names nothing is refused.
//
// A parameter's value replaces the number at its pointer, or, `relative`,
// multiplies it by value^power (power 2 on the Young's modulus is a modal
// frequency scale: bending frequencies go as sqrt(E)). Integers stay integers
// (rounded: a reduced order).
//
// Each sample is a pure function of (spec, index): its values come from
// amb::sweep's counter-based draws (numerics/sweep/sampling.hpp), its row
// from evaluating the patched base, so any shard anywhere writes the same
// row bitwise. A sample that cannot be designed or checked is a row with an
// `error` and no figures, not a failed sweep.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "app/codec/runs.hpp"
#include "numerics/sweep/sampling.hpp"

namespace amb::codec {

enum class SweepMethod { kMonteCarlo, kFullGrid, kLatinHypercube };

struct SweepParameter {
  std::string name;
  std::vector<std::string> pointers;  ///< into the base document: `pointer`, or `pointers` (one value for all)
  bool relative = false;      ///< value scales the base's number by value^power
  double power = 1.0;
  bool integer = false;       ///< the (first) base number is an integer
  std::vector<double> base_values;  ///< per pointer
  sweep::Distribution distribution;  ///< monte-carlo
  std::vector<double> values;        ///< full-grid
  double from = 0.0, to = 0.0;       ///< latin-hypercube
};

struct SweepShard {
  std::size_t first = 0, count = 0;
  std::string results_file;  ///< JSONL, one row a line, appended
};

struct SlurmOptions {
  int tasks = 4;             ///< array tasks (shards)
  int retries = 2;           ///< resubmissions of a failed or killed task
  std::string work_dir;      ///< shard and result files (shared with the nodes)
  std::string amb_path;      ///< the amb binary the tasks run (default: this one)
  std::string partition;     ///< empty: the cluster's default
  double poll_s = 0.5;
  double timeout_s = 3600;
  int threads_per_task = 1;
};

struct SweepSpec {
  nlohmann::json source;  ///< the request as given (shards are written from it)
  nlohmann::json base;    ///< made explicit
  std::string evaluate;   ///< "check" | "design-lqg" | "design-pid"
  std::vector<SweepParameter> parameters;
  SweepMethod method = SweepMethod::kMonteCarlo;
  std::size_t samples = 0;
  std::uint64_t seed = 0;
  std::vector<std::string> pareto;  ///< figures minimised together
  int threads = 0;
  std::string executor = "local";
  SlurmOptions slurm;
  std::optional<SweepShard> shard;
  std::vector<std::string> import_rows;  ///< results files to import instead of evaluating
  std::vector<std::vector<std::uint32_t>> lhs_strata;  ///< latin-hypercube
};

constexpr std::size_t kMaxSweepSamples = 1000000;

/// Shard k of n of `samples`: ceil(samples / n) each, the last ones shorter
/// (what a Slurm array task or a Kubernetes Job index runs).
SweepShard shard_range(std::size_t samples, std::size_t k, std::size_t n);

/// Decodes and validates a sweep request: schema, pointers (each must name a
/// number of the explicit base), distributions, grid size <= 1e6. Throws
/// ConfigError with a pointer into the request.
SweepSpec sweep_spec_from_json(const nlohmann::json& request);

/// The parameter values of sample i (in the order of spec.parameters).
std::vector<double> sample_values(const SweepSpec& spec, std::size_t i);
/// The sample's own seed (a rig's noise, reported in its row).
std::uint64_t sample_seed(const SweepSpec& spec, std::size_t i);
/// The base with sample i's values at their pointers.
nlohmann::json sample_document(const SweepSpec& spec, const std::vector<double>& values);

/// One row: {sample_index, seed, parameters: {name: value}, figures: {...},
/// zone, stable} or with `error` instead of figures.
nlohmann::json evaluate_sample(const SweepSpec& spec, std::size_t i);

/// Zone probabilities, worst cases with their parameters, Spearman rank
/// correlation of each parameter with each figure, the Pareto set (for
/// spec.pareto). Rows in any order; each sample index counted once.
nlohmann::json summarize_sweep(const SweepSpec& spec, const std::vector<nlohmann::json>& rows);

/// The run kind's prepare: sweep_spec_from_json now; the run by executor --
/// a shard (rows appended to its results file), local (a thread pool, rows
/// emitted in index order through ctx), or slurm (sweep_slurm.cpp).
PreparedRun prepare_sweep(const nlohmann::json& request);
nlohmann::json run_sweep(const SweepSpec& spec, const RunContext& ctx);

/// The rows of a results file (JSONL): complete, parseable lines only (a
/// task killed mid-write leaves a torn last line, which is skipped).
std::vector<nlohmann::json> read_sweep_rows(const std::string& path);

/// The Slurm executor: one array task per shard, each `amb run` on its shard
/// file; rows imported (once per sample index) through ctx as result files
/// grow, failed tasks resubmitted up to spec.slurm.retries.
nlohmann::json run_slurm_sweep(const SweepSpec& spec, const RunContext& ctx);

}  // namespace amb::codec
