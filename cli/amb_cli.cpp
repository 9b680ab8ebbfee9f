// amb: the command-line face of the numerical core. JSON in, JSON out.
//
//   amb COMMAND [--request FILE|-] [flags...] [--out FILE]
//
// Every command takes a request document (schema/model_request.schema.json);
// flags are shorthands that fill the same fields, so `--preset paper-rig
// --boundary supported` and a request file saying the same are one path
// through one validator. Errors go to stderr as RFC 9457 problem details
// (with a JSON pointer to the field) and exit with status 2; numerical
// failures exit with 3, a rig fault during a campaign with 4.
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "rt/core/error.hpp"
#include "numerics/design/rotor/rotor_plant.hpp"
#include "app/codec/campaign_commands.hpp"
#include "app/codec/design_commands.hpp"
#include "app/codec/model_commands.hpp"
#include "app/codec/rig_command.hpp"
#include "app/codec/schema.hpp"

using nlohmann::json;

namespace {

const char* kUsage = R"(usage: amb COMMAND [options]

commands (model core):
  preset      print a preset rotor description (--preset paper-rig | paper-rig-nominal)
  modes       natural frequencies and modes (--boundary, --speed-rpm, --count, --shapes; --torsional adds
              the torsional and axial frequencies, apart)
  campbell    Campbell diagram and critical speeds (--speeds FROM:TO:N, --branches, --basis); tabulated
              bearing coefficients read at the rotor speed or, with --coefficients-at mode-frequency,
              at each mode's own frequency (also for modes)
  unbalance   steady-state unbalance response, API 684 AF and separation margin
              (--unbalance POS_M:ME_KGM[:PHASE_DEG] repeatable, --speeds, --op-range MIN:MAX)
  update      calibration: fit rotor parameters (JSON pointers with bounds, e.g. /ambs/1/sensor_position_m)
              to measured natural frequencies and operating data -- closed-loop critical speeds, FRF
              entries, run-up amplitude ratios -- under the request's pid or controller (default the
              paper PID); weighted least squares with 95 % intervals, correlation and the parameters
              the data cannot determine (request: parameters, measured, measurements, pid|controller)
  reduce      per-plane modal state-space model, paper Eq. 4 (--modes N, --zeta Z, --force-at POS_M)
  static      static deflection under gravity and point loads, on bearings (supported) or levitated
              (amb-levitated: each AMB's force, static current and kx, ki at that operating point)
              (--gravity GX:GY, --load POS_M:FX_N:FY_N repeatable, --setpoint actuator|sensor)

commands (controller design; request: schema/design_request.schema.json):
  design-pid  the PID controller file with its checks (--kp --ki --kd apply to every AMB)
  design-lqg  PID + parallel LQG (--lqg LQG1|LQG2, --reduced-order N), or an LQG for any stable
              continuous plant (--plant FILE with q (n x n, plant coordinates) or q_mod, and r,
              re, optionally qe, gn, include: ["gains", "controllers"] for K, L, X, P and the
              continuous controllers; --reduced-order N, at most n)
  reduce      with --system FILE (or "system" in the request): a continuous state space
              {A, B, C, D} to --order N states by balanced
              truncation or singular perturbation (--method truncation | singular-perturbation, DC
              gain kept) or to a minimal realisation (--method minimal); an unstable part is kept
              exactly. (Without a system, reduce is the rotor's plane model, above.)
  check       closed-loop poles, margins and ISO 14839-3 zone of --controller FILE on the rig
              plant (or on --plant FILE); exit status 5 when the loop is unstable
              (design-lqg: exit 5, with design.verdict.reason, when the reduced loop is unstable
               or in ISO zone D)
  campbell-cl Campbell diagram of the rotor in closed loop with its PID (paper Fig. 9)

commands (rig loop; request: schema/rig_request.schema.json):
  rig         run the 10 kHz loop on the simulated rig and print its statistics
              (--seconds S, --mode virtual|realtime, --engine linear|nonlinear, --speed-rpm X,
               --controller FILE, --unbalance-kgm ME, --io sim|udp --peer-port N --udp-timeout-us T)

commands (campaigns on the simulated rig; schemas frf_request, validation_request, runup_request,
step_test_request, paper_request):
  frf         FRF campaign, stepped sine in closed loop, G = Y U^+ (--frequencies START:STOP:N,
              --method stepped-sine|multisine, --threads N, --rig-kx-scale X --rig-ki-scale X
              --rig-delay-s T --noise-rms-m N)
  validate    fit kx, ki and delay to a measured FRF (--measured FILE: an frf result)
  runup       unbalance run-up to --max-rpm at --accel-rpm-s with --unbalance-kgm at the disk, or
              --unbalance POS_M:ME_KGM[:PHASE_DEG] repeatable anywhere on the shaft; Table 3
              (--controller FILE, default the paper PID)
  step-test   20 N step at the plant input (--force-n F, --controller FILE)
  paper       the paper end to end: FRF, validation, LQG1/LQG2, step tests, run-ups, Table 3
              (--frequencies START:STOP:N for a shorter campaign, --csv FILE for Table 3)
  run         a campaign file {"kind": K, "params": {...}} (any run kind of the daemon) -- the headless
              entry point of CI jobs and the container: exit 0 when it completed (amb run FILE = --request FILE);
              a sweep shard file appends its rows to the shard's results file (JSONL)
  sweep       amb sweep FILE: a sweep (schema sweep_request): Monte Carlo or grid over parameters named by
              JSON pointer into a base study; checks (and run-ups, step tests) per sample; executor local
              (threads) or slurm (a job array of shards); prints the summary, --rows FILE writes the rows (JSONL);
              --shard K:N:RESULTS runs shard K of N only, rows appended to RESULTS (a Kubernetes Job index)
  Campaigns print progress to stderr with --progress.

options:
  --request FILE|-   request JSON (schema/model_request.schema.json); flags override its fields
  --rotor FILE       rotor description JSON (schema/rotor.schema.json)
  --preset NAME      paper-rig | paper-rig-nominal
  --boundary B       free-free | supported | amb-levitated
  --delay-samples X  computation delay of the digital loop, samples (design commands)
  --out FILE         write the result there instead of stdout
)";

struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string read_file(const std::string& path, const std::string& flag) {
  if (path == "-") {
    std::stringstream ss;
    ss << std::cin.rdbuf();
    return ss.str();
  }
  std::ifstream f(path);
  if (!f) throw amb::ConfigError("", flag + ": cannot read '" + path + "'");
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

double number(const std::string& s, const std::string& flag) {
  try {
    size_t used = 0;
    const double v = std::stod(s, &used);
    if (used != s.size()) throw std::invalid_argument(s);
    return v;
  } catch (const std::exception&) {
    throw UsageError(flag + ": '" + s + "' is not a number");
  }
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::stringstream ss(s);
  std::string p;
  while (std::getline(ss, p, sep)) parts.push_back(p);
  return parts;
}

void problem(const std::string& title, const std::string& detail, const std::string& pointer, int status) {
  json p = {{"type", "about:blank"}, {"title", title}, {"status", status}, {"detail", detail}};
  if (!pointer.empty()) p["pointer"] = pointer;
  std::cerr << p.dump(2) << "\n";
}

/// The command line, decoded: the command, the request and the flags that
/// fill it, and where the result goes.
struct CommandLine {
  std::string cmd;
  bool design = false, campaign = false;
  json req = json::object();        ///< --request (or empty)
  json over = json::object();       ///< fields set by flags; they override the request's
  json pid_flags = json::object();  ///< --kp --ki --kd
  std::string out_path, csv_path, rows_path;
  bool progress = false;
};

/// Which family cmd belongs to; UsageError for an unknown command.
void classify_command(CommandLine& cl) {
  const std::string& cmd = cl.cmd;
  bool known = false;
  for (const auto& n : amb::codec::model_command_names()) known |= n == cmd;
  for (const auto& n : amb::codec::design_command_names()) cl.design |= n == cmd;
  cl.campaign = cmd == "frf" || cmd == "validate" || cmd == "runup" || cmd == "step-test" || cmd == "paper" ||
                cmd == "run" || cmd == "sweep";
  known |= cl.design || cmd == "rig" || cl.campaign;
  if (!known) throw UsageError("unknown command '" + cmd + "' (see amb --help)");
}

/// The option args[i] (and its value, args[++i]) into cl; UsageError for an
/// unknown option or a malformed value.
void apply_option(const std::vector<std::string>& args, size_t& i, CommandLine& cl) {
  const std::string& a = args[i];
  json& over = cl.over;
  auto value = [&]() -> std::string {
    if (i + 1 >= args.size()) throw UsageError(a + " needs a value");
    return args[++i];
  };
  if (a.empty() || a[0] != '-') {
    // amb run FILE, amb sweep FILE: the request file.
    if (i != 1 || (cl.cmd != "run" && cl.cmd != "sweep")) throw UsageError("unexpected argument '" + a + "'");
    cl.req = amb::codec::parse_json(read_file(a, "FILE"));
  } else if (a == "--request") cl.req = amb::codec::parse_json(read_file(value(), a));
  else if (a == "--rotor") over["rotor"] = amb::codec::parse_json(read_file(value(), a));
  else if (a == "--preset") over["preset"] = value();
  else if (a == "--boundary") over["boundary"] = value();
  else if (a == "--speed-rpm") over["speed_rpm"] = number(value(), a);
  else if (a == "--count") over["count"] = static_cast<int>(number(value(), a));
  else if (a == "--shapes") over["shapes"] = true;
  else if (a == "--torsional") over["torsional_axial"] = true;
  else if (a == "--branches") over["branches"] = static_cast<int>(number(value(), a));
  else if (a == "--basis") over["basis_modes"] = static_cast<int>(number(value(), a));
  else if (a == "--coefficients-at") over["coefficients"]["evaluated_at"] = value();
  else if (a == "--modes") over["n_modes"] = static_cast<int>(number(value(), a));
  else if (a == "--zeta") over["flexible_zeta"] = number(value(), a);
  else if (a == "--force-at") over["force_positions_m"].push_back(number(value(), a));
  else if (a == "--speeds") {
    const auto p = split(value(), ':');
    if (p.size() != 3) throw UsageError("--speeds takes FROM:TO:N");
    over["speed_range"] = {{"from_rpm", number(p[0], a)}, {"to_rpm", number(p[1], a)},
                           {"count", static_cast<int>(number(p[2], a))}};
  } else if (a == "--unbalance") {
    const auto p = split(value(), ':');
    if (p.size() < 2 || p.size() > 3) throw UsageError("--unbalance takes POS_M:ME_KGM[:PHASE_DEG]");
    json u = {{"position_m", number(p[0], a)}, {"mass_eccentricity_kg_m", number(p[1], a)}};
    if (p.size() == 3) u["phase_deg"] = number(p[2], a);
    over["unbalance"].push_back(u);
  } else if (a == "--gravity") {
    const auto p = split(value(), ':');
    if (p.size() != 2) throw UsageError("--gravity takes GX:GY (m/s^2)");
    over["gravity_m_s2"] = {number(p[0], a), number(p[1], a)};
  } else if (a == "--load") {
    const auto p = split(value(), ':');
    if (p.size() != 3) throw UsageError("--load takes POS_M:FX_N:FY_N");
    over["loads"].push_back({{"position_m", number(p[0], a)}, {"force_n", {number(p[1], a), number(p[2], a)}}});
  } else if (a == "--setpoint") {
    over["amb_setpoint"] = value();
  } else if (a == "--op-range") {
    const auto p = split(value(), ':');
    if (p.size() != 2) throw UsageError("--op-range takes MIN:MAX");
    over["operating_range_rpm"] = {number(p[0], a), number(p[1], a)};
  } else if (a == "--controller") over["controller"] = amb::codec::parse_json(read_file(value(), a));
  else if (a == "--plant") over["plant"] = amb::codec::parse_json(read_file(value(), a));
  else if (a == "--system") over["system"] = amb::codec::parse_json(read_file(value(), a));
  else if (a == "--order") over["order"] = static_cast<int>(number(value(), a));
  else if (a == "--method") over["method"] = value();
  else if (a == "--lqg") over["lqg"]["preset"] = value();
  else if (a == "--reduced-order") over["lqg"]["reduced_order"] = static_cast<int>(number(value(), a));
  else if (a == "--delay-samples") over["loop"]["computation_delay_samples"] = number(value(), a);
  else if (a == "--kp" || a == "--ki" || a == "--kd") cl.pid_flags[a.substr(2)] = number(value(), a);
  else if (a == "--seconds") over["seconds"] = number(value(), a);
  else if (a == "--mode") over["mode"] = value();
  else if (a == "--engine") over["engine"] = value();
  else if (a == "--io") over["io"] = value();
  else if (a == "--peer-port") over["peer_port"] = static_cast<int>(number(value(), a));
  else if (a == "--udp-timeout-us") over["udp_timeout_us"] = number(value(), a);
  else if (a == "--unbalance-kgm") over["unbalance_kg_m"] = number(value(), a);
  else if (a == "--out") cl.out_path = value();
  else if (a == "--csv") cl.csv_path = value();
  else if (a == "--rows") cl.rows_path = value();
  else if (a == "--shard") {
    // amb sweep FILE --shard K:N:RESULTS -- shard K of N (a Kubernetes Job index).
    const std::string v = value();
    const auto p = split(v, ':');
    if (p.size() < 3) throw UsageError("--shard takes INDEX:OF:RESULTS_FILE");
    over["shard"] = {{"index", static_cast<int>(number(p[0], a))}, {"of", static_cast<int>(number(p[1], a))},
                     {"results_file", v.substr(p[0].size() + p[1].size() + 2)}};
  }
  else if (a == "--progress") cl.progress = true;
  else if (a == "--threads") over["threads"] = static_cast<int>(number(value(), a));
  else if (a == "--seed") over["seed"] = static_cast<int>(number(value(), a));
  else if (a == "--method") over["method"] = value();
  else if (a == "--measured") over["measured"] = amb::codec::parse_json(read_file(value(), a));
  else if (a == "--max-rpm") over["max_rpm"] = number(value(), a);
  else if (a == "--accel-rpm-s") over["accel_rpm_s"] = number(value(), a);
  else if (a == "--force-n") over["force_n"] = number(value(), a);
  else if (a == "--noise-rms-m") over["rig"]["noise_rms_m"] = number(value(), a);
  else if (a == "--rig-kx-scale") over["rig"]["kx_scale"] = number(value(), a);
  else if (a == "--rig-ki-scale") over["rig"]["ki_scale"] = number(value(), a);
  else if (a == "--rig-delay-s") over["rig"]["delay_s"] = number(value(), a);
  else if (a == "--frequencies") {
    const auto p = split(value(), ':');
    if (p.size() != 3) throw UsageError("--frequencies takes START:STOP:N");
    const json f = {{"start_hz", number(p[0], a)}, {"stop_hz", number(p[1], a)},
                    {"count", static_cast<int>(number(p[2], a))}};
    if (cl.cmd == "paper") over["frf"]["frequencies"] = f;
    else over["frequencies"] = f;
  }
  else throw UsageError("unknown option '" + a + "' (see amb --help)");
}

/// The request the command runs on: the request file with the flags laid
/// over it, the PID flags applied, and the paper rig where a model command
/// names no rotor.
json effective_request(const CommandLine& cl) {
  json req = cl.req;
  if (!req.is_object()) throw amb::ConfigError("", "the request must be a JSON object");
  for (auto it = cl.over.begin(); it != cl.over.end(); ++it) {
    if (it.key() == "rotor") req.erase("preset");
    if (it.key() == "preset") req.erase("rotor");
    // Flags that set one field of an object (--lqg, --reduced-order, --delay-samples, the paper's
    // --frequencies) keep the request's other fields of it: `--lqg LQG1` on a request with
    // lqg.output_scale designs with that scale.
    const bool field_of_object = it.key() == "lqg" || it.key() == "loop" || it.key() == "frf";
    if (field_of_object && req.contains(it.key()) && req[it.key()].is_object())
      req[it.key()].update(it.value());
    else
      req[it.key()] = it.value();
  }
  if (!cl.pid_flags.empty()) {
    // The same gains on every AMB; unspecified ones from the request's first PID or the default.
    json base;
    if (req.contains("pid") && !req["pid"].empty()) {
      base = req["pid"][0];
    } else {
      const auto d = amb::design::rotor::paper_rig_pid().front();
      base = {{"kp", d.kp}, {"ki", d.ki}, {"kd", d.kd}, {"derivative_cutoff_hz", d.derivative_cutoff_hz},
              {"output_limit", d.output_limit}};
    }
    for (auto it = cl.pid_flags.begin(); it != cl.pid_flags.end(); ++it) base[it.key()] = it.value();
    req["pid"] = json::array({base});  // one entry: the same gains on every AMB
  }
  if (cl.cmd != "rig" && !cl.campaign && !req.contains("rotor") && !req.contains("preset") && !req.contains("plant"))
    req["preset"] = "paper-rig";
  return req;
}

/// A campaign through the daemon's run-kind registry, with progress on
/// stderr when asked for.
json run_campaign(const std::string& cmd, json req, bool progress, const std::string& rows_path) {
  const amb::codec::RunKind* kind = nullptr;
  if (cmd == "run") {
    // A campaign file: {"kind": <run kind>, "params": {...}} (the daemon's POST /api/v1/runs body).
    if (!req.contains("kind") || !req.at("kind").is_string())
      throw amb::ConfigError("/kind", "a campaign file names its run kind");
    kind = amb::codec::find_run_kind(req.at("kind").get<std::string>());
    if (kind == nullptr) throw amb::ConfigError("/kind", "unknown run kind '" + req.at("kind").get<std::string>() + "'");
    json params = req.value("params", json::object());
    req = params;
  } else {
    kind = amb::codec::find_run_kind(cmd == "validate" ? "validation" : cmd);
  }
  amb::codec::RunContext ctx;
  std::ofstream rows;
  if (!rows_path.empty()) {
    rows.open(rows_path);
    if (!rows) throw amb::ConfigError("", "--rows: cannot write '" + rows_path + "'");
    ctx.point = [&rows](const json& row) { rows << row.dump() << "\n"; };
  }
  const auto t0 = std::chrono::steady_clock::now();
  if (progress)
    ctx.progress = [t0](double done, double total) {
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::cerr << "progress " << done << " / " << total;
      if (done > 0 && total > done) std::cerr << ", eta " << el / done * (total - done) << " s";
      std::cerr << "\n";
    };
  return kind->run(req, ctx);
}

/// The result to --out (or stdout) and Table 3 to --csv.
void write_result(const CommandLine& cl, const json& result) {
  if (!cl.csv_path.empty()) {
    if (cl.cmd != "paper") throw UsageError("--csv is for the paper command (Table 3)");
    std::ofstream f(cl.csv_path);
    if (!f) throw amb::ConfigError("", "--csv: cannot write '" + cl.csv_path + "'");
    f << amb::codec::table3_csv(result);
  }
  if (cl.out_path.empty()) {
    std::cout << result.dump(2) << "\n";
  } else {
    std::ofstream f(cl.out_path);
    if (!f) throw amb::ConfigError("", "--out: cannot write '" + cl.out_path + "'");
    f << result.dump(2) << "\n";
  }
}

/// Runs the command line (after the usage check); the exit status.
int run(const std::vector<std::string>& args) {
  CommandLine cl;
  cl.cmd = args[0];
  classify_command(cl);
  for (size_t i = 1; i < args.size(); ++i) apply_option(args, i, cl);
  const json req = effective_request(cl);
  const std::string& cmd = cl.cmd;
  const json result = cl.campaign ? run_campaign(cmd, req, cl.progress, cl.rows_path)
                      : cmd == "rig" ? amb::codec::run_rig(req)
                      : cmd == "reduce" && req.contains("system") ? amb::codec::run_design_command("reduce-system", req)
                      : cl.design    ? amb::codec::run_design_command(cmd, req)
                                     : amb::codec::run_model_command(cmd, req);
  write_result(cl, result);
  if (cmd == "check" && !result.value("stable", false)) return 5;
  // A PID+LQG whose reduced loop fails its checks is refused, with the reason
  // in design.verdict (the file is still written, for inspection).
  if (cmd == "design-lqg" && result.contains("design") && result.at("design").contains("verdict") &&
      !result.at("design").at("verdict").value("accepted", true)) {
    std::cerr << "amb design-lqg: refused: " << result.at("design").at("verdict").value("reason", "") << "\n";
    return 5;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    std::cout << kUsage;
    return args.empty() ? 2 : 0;
  }
  try {
    return run(args);
  } catch (const UsageError& e) {
    problem("Bad command line", e.what(), "", 400);
    return 2;
  } catch (const amb::ConfigError& e) {
    problem("Invalid input", e.detail(), e.field(), 422);
    return 2;
  } catch (const amb::NumericError& e) {
    problem("Numerical failure", e.what(), "", 500);
    return 3;
  } catch (const amb::campaign::RigFault& e) {
    problem("Rig fault", e.what(), "", 409);
    return 4;
  } catch (const std::exception& e) {
    problem("Internal error", e.what(), "", 500);
    return 4;
  }
}
