// ambd: the supervisory daemon (REST + WebSocket over the live rig, runs,
// storage). main() only wires the pieces in dependency order and tears them
// down in reverse: storage -> stream hub -> live rig -> runs -> router ->
// server; on SIGINT/SIGTERM the server returns, runs are aborted and recorded
// as aborted, the rig loop stops, the database closes.
//
//   ambd [--bind ADDR] [--port N] [--db FILE] [--web DIR] [--auth] [--config FILE]
//        [--allow-host HOST]... [--allow-origin URL]...
//        [--campaign-threads N] [--max-queued-runs Q] [--http-threads N] [--compute-queue N] [--compute-timeout S]
//        [--io sim|udp --peer-port N [--peer-address A]]
//        [--levitate] [--rt-priority P] [--rt-cpu C] [--no-lock-memory] [--watchdog-overruns N]
//        [--sim-rig JSON] [--unbalance-kgm ME] [--rig-model FILE|JSON] [--trial-window-s S]
//        [--stop-decel-rpm-s R]
//
// The rig profile (app/rig_profile.hpp) is what controller activations are
// checked against: on the simulated rig its truth, on hardware the model the
// operator gives with --rig-model (schema/rig_profile.schema.json; without
// it the nominal paper rig, with a warning); PUT /api/v1/rig/profile replaces
// it with a validated model.
//
// The simulated rig (--io sim, the default) is the paper rig whose truth
// differs from the nominal model as in the paper's validation story: kx +12 %,
// ki -7 %, a 150 us loop delay, 0.5 um rms sensor noise, and 1e-5 kg m of
// unbalance at the disk (--sim-rig '{"kx_scale": 1, ...}' to change it). The
// live rig plays it, and every rig-time run that gives no "rig" of its own
// runs on it, so an FRF campaign started from the dashboard has something to
// find.
//   ambd token create|list|revoke|audit ... (daemon/app/token_cli.hpp)
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>
#include <optional>
#include <string>
#include <vector>

#include "app/rig_profile.hpp"
#include "daemon/api/router.hpp"
#include "daemon/app/token_cli.hpp"
#include "daemon/net/http_server.hpp"
#include "rt/core/error.hpp"
#include "app/codec/design_commands.hpp"
#include "app/codec/campaign_commands.hpp"
#include "app/codec/schema.hpp"

using namespace amb::daemon;
using nlohmann::json;

namespace {

constexpr const char* kSafeControllerName = "PID (paper rig, safe)";

int usage(int code) {
  std::fputs(
      "usage: ambd [--bind ADDR] [--port N] [--db FILE] [--web DIR] [--auth] [--config FILE]\n"
      "            [--allow-host HOST]... [--allow-origin URL]...\n"
      "            [--campaign-threads N] [--max-queued-runs Q] [--http-threads N] [--compute-queue N]\n"
      "            [--compute-timeout S]\n"
      "            [--io sim|udp --peer-port N [--peer-address A]]\n"
      "            [--levitate] [--rt-priority P] [--rt-cpu C] [--no-lock-memory] [--watchdog-overruns N]\n"
      "            [--sim-rig JSON] [--unbalance-kgm ME] [--rig-model FILE|JSON] [--trial-window-s S]\n"
      "            [--stop-decel-rpm-s R]\n"
      "       ambd token create --role viewer|operator [--db FILE]\n"
      "       ambd token list|audit [--db FILE];  ambd token revoke ID [--db FILE]\n"
      "Binds 127.0.0.1:8080 by default; --port 0 picks a free port. The first stdout line is\n"
      "{\"listening\":\"http://ADDR:PORT\"}. Binding beyond loopback requires --auth.\n"
      "Browsers: Host must be loopback, the bind address or an --allow-host; a page's Origin must be\n"
      "the daemon's own or an --allow-origin (docs/API.md).\n",
      code == 0 ? stdout : stderr);
  return code;
}

bool is_loopback(const std::string& a) {
  return a == "localhost" || a == "::1" || a.rfind("127.", 0) == 0;
}

std::string default_web_dir(const char* argv0) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_directory(AMB_DEFAULT_WEB_DIR, ec)) return AMB_DEFAULT_WEB_DIR;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  const fs::path near = (ec ? fs::path(argv0) : exe).parent_path() / "web";
  return fs::is_directory(near, ec) ? near.string() : std::string();
}

/// A JSON document given inline ('{...}') or as a file name.
json read_json_arg(const std::string& v) {
  if (!v.empty() && v.front() == '{') return amb::codec::parse_json(v);
  std::ifstream in(v);
  if (!in) throw amb::ConfigError("/rig_model", "cannot read " + v);
  std::stringstream ss;
  ss << in.rdbuf();
  return amb::codec::parse_json(ss.str());
}

/// The profile activations are checked against (see the header).
amb::app::RigProfile configured_profile(const json& cfg, const LiveRigOptions& ro) {
  amb::app::RigProfile p;
  if (cfg.contains("rig_model")) {
    p = amb::app::profile_from_json(cfg.at("rig_model"), "/rig_model");
  } else if (ro.io == "sim") {
    p = amb::app::simulated_truth_profile(ro.sim_rig);
  } else {
    std::fprintf(stderr, "ambd: --io udp without --rig-model: activation checks use the nominal paper rig\n");
    p = amb::app::paper_rig_profile();
  }
  p.io = ro.io;
  return p;
}

/// The command-line flags into `cfg` (flags win over the config file).
std::optional<int> apply_flags(int argc, char** argv, json& cfg) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&](const char* key) -> std::string {
      if (i + 1 >= argc) throw amb::ConfigError("", std::string(a) + " needs a value");
      (void)key;
      return argv[++i];
    };
    auto next_int = [&](const char* key) { return std::stoi(next(key)); };
    if (a == "--help" || a == "-h") return usage(0);
    if (a == "--version") {
      std::printf("ambd %s\n", AMB_VERSION);
      return 0;
    }
    if (a == "--config") ++i;
    else if (a == "--bind") cfg["bind"] = next("bind");
    else if (a == "--port") cfg["port"] = next_int("port");
    else if (a == "--db") cfg["db"] = next("db");
    else if (a == "--web") cfg["web"] = next("web");
    else if (a == "--auth") cfg["auth"] = true;
    else if (a == "--campaign-threads") cfg["campaign_threads"] = next_int("campaign_threads");
    else if (a == "--http-threads") cfg["http_threads"] = next_int("http_threads");
    else if (a == "--compute-queue") cfg["compute_queue"] = next_int("compute_queue");
    else if (a == "--compute-timeout") cfg["compute_timeout_s"] = std::stod(next("compute_timeout_s"));
    else if (a == "--allow-host") cfg["allow_hosts"].push_back(next("allow_hosts"));
    else if (a == "--allow-origin") cfg["allow_origins"].push_back(next("allow_origins"));
    else if (a == "--io") cfg["io"] = next("io");
    else if (a == "--peer-address") cfg["peer_address"] = next("peer_address");
    else if (a == "--peer-port") cfg["peer_port"] = next_int("peer_port");
    else if (a == "--levitate") cfg["levitate"] = true;
    else if (a == "--rt-priority") cfg["rt_priority"] = next_int("rt_priority");
    else if (a == "--rt-cpu") cfg["rt_cpu"] = next_int("rt_cpu");
    else if (a == "--no-lock-memory") cfg["lock_memory"] = false;
    else if (a == "--watchdog-overruns") cfg["watchdog_overruns"] = next_int("watchdog_overruns");
    else if (a == "--sim-rig") cfg["sim_rig"] = amb::codec::parse_json(next("sim_rig"));
    else if (a == "--unbalance-kgm") cfg["unbalance_kg_m"] = std::stod(next("unbalance_kg_m"));
    else if (a == "--max-queued-runs") cfg["max_queued_runs"] = next_int("max_queued_runs");
    else if (a == "--rig-model") cfg["rig_model"] = read_json_arg(next("rig_model"));
    else if (a == "--trial-window-s") cfg["trial_window_s"] = std::stod(next("trial_window_s"));
    else if (a == "--stop-decel-rpm-s") cfg["stop_decel_rpm_s"] = std::stod(next("stop_decel_rpm_s"));
    else throw amb::ConfigError("", "unknown option " + a);
  }
  return std::nullopt;
}

/// The config file (--config), then the flags over it. Returns the exit
/// status when ambd must stop here (--help, --version, a bad option).
std::optional<int> read_config(int argc, char** argv, json& cfg) {
  std::string config_file;
  for (int i = 1; i < argc; ++i)
    if (std::string(argv[i]) == "--config" && i + 1 < argc) config_file = argv[i + 1];
  try {
    if (!config_file.empty()) {
      std::ifstream in(config_file);
      if (!in) throw amb::ConfigError("", "cannot read " + config_file);
      std::stringstream ss;
      ss << in.rdbuf();
      cfg = amb::codec::parse_json(ss.str());
      amb::codec::validate_schema("api_config", cfg);
    }
    if (auto code = apply_flags(argc, argv, cfg)) return code;
    amb::codec::validate_schema("api_config", cfg);
  } catch (const amb::ConfigError& e) {
    std::fprintf(stderr, "ambd: %s\n", e.what());
    return usage(2);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ambd: bad option value (%s)\n", e.what());
    return usage(2);
  }
  return std::nullopt;
}

ServerOptions server_options(const json& cfg, const std::string& bind) {
  ServerOptions sv;
  sv.bind = bind;
  sv.port = static_cast<std::uint16_t>(cfg.value("port", 8080));
  sv.handler_threads = cfg.value("http_threads", 2);
  sv.compute_queue = cfg.value("compute_queue", 16);
  sv.compute_timeout_s = cfg.value("compute_timeout_s", 30.0);
  sv.allowed_hosts = cfg.value("allow_hosts", std::vector<std::string>{});
  sv.allowed_origins = cfg.value("allow_origins", std::vector<std::string>{});
  return sv;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && std::string(argv[1]) == "token") return token_cli(argc, argv);
  json cfg = json::object();
  if (auto code = read_config(argc, argv, cfg)) return *code;

  const std::string bind = cfg.value("bind", "127.0.0.1");
  const bool auth = cfg.value("auth", false);
  if (!is_loopback(bind) && !auth) {
    std::fprintf(stderr, "ambd: refusing to bind %s without --auth (only loopback may go unauthenticated)\n",
                 bind.c_str());
    return 2;
  }

  std::unique_ptr<Store> store;
  try {
    store = std::make_unique<Store>(cfg.value("db", "ambd.sqlite"));
  } catch (const SchemaTooNew& e) {
    std::fprintf(stderr, "ambd: %s\n", e.what());
    return 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ambd: %s\n", e.what());
    return 1;
  }

  try {
    const int interrupted = store->mark_interrupted();
    if (interrupted > 0) std::fprintf(stderr, "ambd: %d run(s) left by a previous daemon marked interrupted\n", interrupted);

    json safe = store->controller_by_name(kSafeControllerName).value_or(json());
    if (safe.is_null()) {
      json file = amb::codec::run_design_command("design-pid", json{{"preset", "paper-rig"}});
      file["name"] = kSafeControllerName;
      safe = store->insert_controller(kSafeControllerName, "pid", file, std::nullopt);
    }

    StreamHub hub;
    LiveRigOptions ro;
    ro.io = cfg.value("io", "sim");
    ro.peer_address = cfg.value("peer_address", "127.0.0.1");
    ro.peer_port = cfg.value("peer_port", 0);
    ro.levitate_at_start = cfg.value("levitate", false);
    ro.policy.priority = cfg.value("rt_priority", 80);
    ro.policy.cpu = cfg.value("rt_cpu", -1);
    ro.policy.lock_memory = cfg.value("lock_memory", true);
    // The watchdog guards hardware against a loop that stops keeping time. On
    // the simulated rig a late tick is integrated exactly by the backend (the
    // plant sees the held current, as a real rig would), and a shared machine
    // without an isolated core overruns in bursts of a few ticks: the sim
    // default allows 100 consecutive overruns (10 ms); udp (hardware) keeps
    // the loop's 3.
    ro.watchdog_overruns = cfg.value("watchdog_overruns", ro.io == "sim" ? 100 : ro.watchdog_overruns);
    const json sim_rig = cfg.value("sim_rig", amb::codec::paper_rig_truth_json());
    ro.sim_rig = sim_rig;
    ro.unbalance_kg_m = cfg.value("unbalance_kg_m", 1e-5);
    ro.trial_window_s = cfg.value("trial_window_s", ro.trial_window_s);
    ro.stop_decel_rpm_s = cfg.value("stop_decel_rpm_s", ro.stop_decel_rpm_s);
    const amb::app::RigProfile profile = configured_profile(cfg, ro);
    EventLog events(*store, hub);
    LiveRig rig(ro, hub);
    rig.set_event_log(&events);
    rig.start(amb::codec::controller_from_json(safe.at("file")), static_cast<std::uint32_t>(safe.at("id").get<int>()),
              kSafeControllerName);

    RunManagerOptions rmo;
    rmo.campaign_threads = cfg.value("campaign_threads", 2);
    rmo.max_queued_runs = cfg.value("max_queued_runs", rmo.max_queued_runs);
    if (ro.io == "sim") rmo.sim_rig = sim_rig;
    RunManager runs(*store, hub, &rig, rmo);

    ServiceOptions so;
    so.auth_required = auth;
    so.web_dir = cfg.contains("web") ? cfg.at("web").get<std::string>() : default_web_dir(argv[0]);
    ActivationOptions ao;
    ao.policy.refusals_overridable = ro.trial_window_s > 0;
    ActivationService activation(rig, &events, profile, ao);
    Services services{*store, runs, rig, hub, so, &events, &activation};
    Router router;
    const ServerOptions sv = server_options(cfg, bind);
    bool all_ended = true;
    {
      HttpServer server(sv, router, services);
      const std::string host = bind.find(':') != std::string::npos ? "[" + bind + "]" : bind;
      std::printf("%s\n", json{{"listening", "http://" + host + ":" + std::to_string(server.port())}}.dump().c_str());
      std::fflush(stdout);
      std::fprintf(stderr, "ambd %s: db %s, web %s, auth %s, rig %s\n", AMB_VERSION, store->db().path().c_str(),
                   so.web_dir.empty() ? "(none)" : so.web_dir.c_str(), auth ? "on" : "off", ro.io.c_str());
      server.run();
      std::fprintf(stderr, "ambd: shutting down\n");
      all_ended = runs.shutdown(std::chrono::seconds(3));
      rig.stop();
      events.flush();
      all_ended = all_ended && server.handlers_ended();
    }
    store->db().close();
    if (!all_ended) {
      // A run function that does not poll its abort flag, or an HTTP handler
      // (a Campbell sweep), is still computing; runs were recorded as aborted
      // and the database is closed, so nothing of it can be written any
      // more: leave without waiting for it.
      std::fprintf(stderr, "ambd: a run or a request was still computing at exit (runs are recorded as aborted)\n");
      std::fflush(stderr);
      std::_Exit(0);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ambd: %s\n", e.what());
    return 1;
  }
  return 0;
}
