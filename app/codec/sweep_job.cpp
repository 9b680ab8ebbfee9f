// Running a sweep: a shard of it (one array task's samples, appended to a
// JSONL results file that survives the task being killed), the whole of it
// on a local thread pool, or on a Slurm cluster (sweep_slurm.cpp).
#include <malloc.h>

#include <chrono>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <set>

#include "app/codec/schema.hpp"
#include "app/codec/sweep.hpp"
#include "numerics/campaign/workers.hpp"
#include "rt/core/error.hpp"

namespace amb::codec {

using nlohmann::json;

std::vector<json> read_sweep_rows(const std::string& path) {
  std::vector<json> rows;
  std::ifstream f(path);
  std::string line;
  while (std::getline(f, line)) {
    if (f.eof()) break;  // no newline yet: a row being written (or torn)
    json r = json::parse(line, nullptr, false);
    if (!r.is_discarded() && r.is_object() && r.contains("sample_index")) rows.push_back(std::move(r));
  }
  return rows;
}

namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Each sample assembles the FEM model afresh (nine dense n_dof^2 matrices of
// a few hundred kB, its rotor differs per sample): glibc serves blocks that
// large by mmap and hands them back on free, so every sample paid page
// faults for fresh zero pages, half its time (perf: 1,000 samples of the
// paper rig, 26 s user + 6 s sys). Kept in the heap they are reused: 18 ms
// a sample instead of 35. Process-wide, set once; the memory kept is bounded
// by the peak a worker needs anyway.
void keep_large_blocks_in_heap() {
  static std::once_flag once;
  std::call_once(once, [] {
    mallopt(M_MMAP_THRESHOLD, 256 << 20);
    mallopt(M_TRIM_THRESHOLD, 256 << 20);
  });
}

/// Evaluates `indices` on the pool; emit(row) on the caller in order.
void evaluate_all(const SweepSpec& spec, const std::vector<std::size_t>& indices, const RunContext& ctx,
                  const std::function<void(json&)>& emit) {
  keep_large_blocks_in_heap();
  const int n = static_cast<int>(indices.size());
  const bool done = campaign::run_indexed<int, json>(
      n, spec.threads, [] { return 0; },
      [&](int&, int k) { return evaluate_sample(spec, indices[static_cast<size_t>(k)]); },
      [&](int k, json& row) {
        emit(row);
        ctx.report(k + 1, n);
      },
      ctx.abort);
  if (!done) throw RunAborted();
}

// A shard: the samples its results file does not hold yet (a resubmitted
// task continues), each row a line, flushed as it is done.
json run_shard(const SweepSpec& spec, const RunContext& ctx) {
  const auto t0 = std::chrono::steady_clock::now();
  const SweepShard& sh = *spec.shard;
  std::set<std::size_t> have;
  for (const auto& r : read_sweep_rows(sh.results_file)) have.insert(r.at("sample_index").get<std::size_t>());
  std::vector<std::size_t> missing;
  for (std::size_t i = sh.first; i < sh.first + sh.count; ++i)
    if (!have.count(i)) missing.push_back(i);
  {
    std::ifstream in(sh.results_file, std::ios::binary | std::ios::ate);
    if (in && in.tellg() > 0) {  // a torn last line gets its own line end: the next row starts clean
      in.seekg(-1, std::ios::end);
      if (in.get() != '\n') std::ofstream(sh.results_file, std::ios::app) << '\n';
    }
  }
  std::ofstream out(sh.results_file, std::ios::app);
  if (!out) throw ConfigError("/shard/results_file", "cannot write '" + sh.results_file + "'");
  evaluate_all(spec, missing, ctx, [&](json& row) {
    out << row.dump() << '\n';
    out.flush();
    ctx.emit(row);
  });
  return {{"shard", {{"first", sh.first}, {"count", sh.count}, {"results_file", sh.results_file}}},
          {"rows_written", missing.size()}, {"rows_present", have.size()}, {"elapsed_s", seconds_since(t0)}};
}

json run_local(const SweepSpec& spec, const RunContext& ctx) {
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::size_t> all(spec.samples);
  for (std::size_t i = 0; i < spec.samples; ++i) all[i] = i;
  std::vector<json> rows;
  rows.reserve(spec.samples);
  evaluate_all(spec, all, ctx, [&](json& row) {
    ctx.emit(row);
    rows.push_back(std::move(row));
  });
  return {{"executor", "local"}, {"threads", campaign::worker_count(spec.threads, static_cast<int>(spec.samples))},
          {"evaluate", spec.evaluate}, {"elapsed_s", seconds_since(t0)}, {"summary", summarize_sweep(spec, rows)}};
}

// Results files written elsewhere (a Kubernetes Indexed Job): each sample
// index once, rows outside the sweep refused.
json run_import(const SweepSpec& spec, const RunContext& ctx) {
  std::map<std::size_t, json> rows;
  for (const auto& path : spec.import_rows) {
    if (!std::ifstream(path)) throw ConfigError("/import_rows", "cannot read '" + path + "'");
    for (auto& r : read_sweep_rows(path)) {
      const auto i = r.at("sample_index").get<std::size_t>();
      if (i >= spec.samples) throw ConfigError("/import_rows", "'" + path + "' holds sample " + std::to_string(i) + ", beyond this sweep");
      if (rows.count(i)) continue;
      ctx.emit(r);
      rows.emplace(i, std::move(r));
    }
  }
  std::vector<json> list;
  for (auto& [i, r] : rows) list.push_back(std::move(r));
  return {{"executor", "import"}, {"files", spec.import_rows}, {"summary", summarize_sweep(spec, list)}};
}

}  // namespace

json run_sweep(const SweepSpec& spec, const RunContext& ctx) {
  if (spec.shard) return run_shard(spec, ctx);
  if (!spec.import_rows.empty()) return run_import(spec, ctx);
  if (spec.executor == "slurm") return run_slurm_sweep(spec, ctx);
  return run_local(spec, ctx);
}

PreparedRun prepare_sweep(const json& request) {
  auto spec = std::make_shared<const SweepSpec>(sweep_spec_from_json(request));
  return [spec](const RunContext& ctx) { return run_sweep(*spec, ctx); };
}

}  // namespace amb::codec
