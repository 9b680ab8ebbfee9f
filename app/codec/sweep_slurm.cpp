// The Slurm executor of a sweep: a job array of shards on an existing
// cluster, the same `amb run` entry point in every task.
//
// Why files and polling rather than a callback from the tasks: the tasks run
// on nodes that may not reach ambd, and a results file on the shared work
// directory is what survives anything (the task being killed, the node
// failing, ambd restarting). Each task appends its rows to its own JSONL
// file, flushed a row at a time; this driver reads the files as they grow and
// imports each sample index once (rows of a resubmitted task that are
// already in are skipped by the task itself and, should it write one again,
// by the import). A task is known to have ended when squeue no longer lists
// it (the array's job name is this sweep's own); if its shard is incomplete
// then, it failed or was killed, and that one index is resubmitted, up to
// `retries` times. Files are read after squeue answers, so a task that had
// finished has all its rows on disk.
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <thread>

#include "app/codec/sweep.hpp"
#include "rt/core/error.hpp"

namespace amb::codec {

using nlohmann::json;

namespace {

std::string shell_quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

/// Runs a shell command; its stdout. Throws NumericError with `what` on a
/// non-zero exit.
std::string shell(const std::string& cmd, const std::string& what) {
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (p == nullptr) throw NumericError(what + ": cannot run '" + cmd + "'");
  std::string out;
  char buf[4096];
  for (size_t n; (n = fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
  const int rc = pclose(p);
  if (rc != 0) throw NumericError(what + " failed (status " + std::to_string(rc) + "): " + out);
  return out;
}

// The amb binary the tasks run when the request names none: this process
// when it is amb; else (ambd) the amb beside it, as the image installs them;
// else amb on the PATH.
std::string default_amb() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return "amb";
  const std::string self(buf, static_cast<size_t>(n));
  const std::string dir = self.substr(0, self.rfind('/') + 1);
  if (self.substr(dir.size()) == "amb") return self;
  return access((dir + "amb").c_str(), X_OK) == 0 ? dir + "amb" : std::string("amb");
}

struct Shard {
  std::size_t first = 0, count = 0;
  std::string file, rows;
  int attempts = 0;
  bool complete = false;
};

struct SlurmSweep {
  const SweepSpec& spec;
  std::string dir, name, script;
  std::vector<Shard> shards;
  std::map<std::size_t, json> imported;  ///< by sample index: each once
  std::vector<std::string> jobs;
  json resubmitted = json::array();
};

void write_shards(SlurmSweep& s) {
  const SweepSpec& spec = s.spec;
  const std::size_t n = static_cast<std::size_t>(spec.slurm.tasks);
  for (std::size_t k = 0; k < n; ++k) {
    Shard sh;
    const SweepShard range = shard_range(spec.samples, k, n);
    sh.first = range.first;
    sh.count = range.count;
    sh.file = s.dir + "/shard_" + std::to_string(k) + ".json";
    sh.rows = s.dir + "/rows_" + std::to_string(k) + ".jsonl";
    json params = spec.source;
    params.erase("executor");
    params["threads"] = spec.slurm.threads_per_task;
    params["shard"] = {{"first", sh.first}, {"count", sh.count}, {"results_file", sh.rows}};
    std::ofstream(sh.file) << json{{"kind", "sweep"}, {"params", params}}.dump() << "\n";
    s.shards.push_back(sh);
  }
}

void write_script(SlurmSweep& s) {
  const std::string amb = s.spec.slurm.amb_path.empty() ? default_amb() : s.spec.slurm.amb_path;
  s.script = s.dir + "/sweep.sbatch";
  std::ofstream f(s.script);
  f << "#!/bin/sh\n#SBATCH --job-name=" << s.name << "\n#SBATCH --output=" << s.dir << "/task_%a.log\n"
    << "#SBATCH --cpus-per-task=" << s.spec.slurm.threads_per_task << "\n";
  if (!s.spec.slurm.partition.empty()) f << "#SBATCH --partition=" << s.spec.slurm.partition << "\n";
  f << "exec " << shell_quoted(amb) << " run " << shell_quoted(s.dir) << "/shard_${SLURM_ARRAY_TASK_ID}.json --out "
    << shell_quoted(s.dir) << "/result_${SLURM_ARRAY_TASK_ID}.json\n";
}

std::string submit(SlurmSweep& s, const std::string& array) {
  std::string id = shell("sbatch --parsable --array=" + array + " " + shell_quoted(s.script), "sbatch");
  id = id.substr(0, id.find_first_of(";\n"));
  s.jobs.push_back(id);
  return id;
}

/// Array indices squeue lists for this sweep (pending, running, completing);
/// none when squeue does not answer (a busy controller: nothing is judged
/// ended on such a poll).
std::optional<std::set<std::size_t>> listed_tasks(const SlurmSweep& s) {
  std::set<std::size_t> out;
  std::string text;
  try {
    text = shell("squeue -h -r -n " + shell_quoted(s.name) + " -o '%K %T'", "squeue");
  } catch (const NumericError&) {
    return std::nullopt;
  }
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t end = text.find('\n', pos);
    const std::string line = text.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
    pos = end == std::string::npos ? text.size() : end + 1;
    if (!line.empty() && std::isdigit(static_cast<unsigned char>(line[0]))) out.insert(std::stoul(line));
  }
  return out;
}

void import_rows(SlurmSweep& s, Shard& sh, const RunContext& ctx) {
  std::size_t mine = 0;
  for (auto& row : read_sweep_rows(sh.rows)) {
    const auto i = row.at("sample_index").get<std::size_t>();
    if (i < sh.first || i >= sh.first + sh.count) continue;
    ++mine;
    if (s.imported.count(i)) continue;
    ctx.emit(row);
    s.imported.emplace(i, std::move(row));
  }
  sh.complete = mine >= sh.count && [&] {
    for (std::size_t i = sh.first; i < sh.first + sh.count; ++i)
      if (!s.imported.count(i)) return false;
    return true;
  }();
}

// One look at the cluster: import what arrived, resubmit what ended short.
bool poll_once(SlurmSweep& s, const RunContext& ctx) {
  const auto listed = listed_tasks(s);
  bool all = true;
  for (std::size_t k = 0; k < s.shards.size(); ++k) {
    Shard& sh = s.shards[k];
    if (sh.complete) continue;
    import_rows(s, sh, ctx);
    if (sh.complete || !listed || listed->count(k)) {
      all &= sh.complete;
      continue;
    }
    all = false;
    if (sh.attempts > s.spec.slurm.retries)
      throw NumericError("sweep shard " + std::to_string(k) + " ended without its rows after " +
                         std::to_string(sh.attempts) + " attempts (see " + s.dir + "/task_" + std::to_string(k) + ".log)");
    ++sh.attempts;
    s.resubmitted.push_back({{"task", k}, {"attempt", sh.attempts}, {"job", submit(s, std::to_string(k))}});
  }
  ctx.report(static_cast<double>(s.imported.size()), static_cast<double>(s.spec.samples));
  return all;
}

void cancel(const SlurmSweep& s) {
  try {
    shell("scancel -n " + shell_quoted(s.name), "scancel");
  } catch (const NumericError&) {
  }
}

}  // namespace

json run_slurm_sweep(const SweepSpec& spec, const RunContext& ctx) {
  const auto t0 = std::chrono::steady_clock::now();
  SlurmSweep s{spec, spec.slurm.work_dir, "", "", {}, {}, {}, json::array()};
  ::mkdir(s.dir.c_str(), 0755);
  s.name = "amb-sweep-" + std::to_string(std::hash<std::string>{}(s.dir + spec.source.dump()) % 1000000007ull);
  write_shards(s);
  write_script(s);
  submit(s, "0-" + std::to_string(s.shards.size() - 1));
  for (auto& sh : s.shards) sh.attempts = 1;
  const auto wait = std::chrono::duration<double>(spec.slurm.poll_s);
  while (!poll_once(s, ctx)) {
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if ((ctx.abort != nullptr && ctx.abort->load()) || el > spec.slurm.timeout_s) {
      cancel(s);
      if (el > spec.slurm.timeout_s) throw NumericError("sweep: the Slurm array did not finish within timeout_s");
      throw RunAborted();
    }
    std::this_thread::sleep_for(wait);
  }
  std::vector<json> rows;
  for (auto& [i, r] : s.imported) rows.push_back(std::move(r));
  const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return {{"executor", "slurm"}, {"jobs", s.jobs}, {"tasks", s.shards.size()}, {"resubmitted", s.resubmitted},
          {"work_dir", s.dir}, {"evaluate", spec.evaluate}, {"elapsed_s", el}, {"summary", summarize_sweep(spec, rows)}};
}

}  // namespace amb::codec
