#include "app/codec/rig_command.hpp"

#include <algorithm>
#include <cmath>
#include <thread>

#include "rt/core/error.hpp"
#include "numerics/design/rotor/rotor_plant.hpp"
#include "rt/io/sim_backend.hpp"
#include "rt/io/udp_backend.hpp"
#include "rt/loop/loop.hpp"
#include "numerics/model/fem.hpp"
#include "app/codec/model_commands.hpp"
#include "app/codec/schema.hpp"

namespace amb::codec {

using nlohmann::json;

namespace {

json histogram_json(const loop::LatencyHistogram& h) {
  return {{"p50", h.percentile(0.5)}, {"p99", h.percentile(0.99)}, {"max", h.max()}};
}

/// The backend a rig request runs on: the simulated rig, or the UDP link to a
/// rig controller.
struct RigBackend {
  std::unique_ptr<loop::IoBackend> backend;
  bool udp = false;
  int plant_states = 0;  ///< simulated rig only
};

/// The rotor of a rig request: its own, or its preset (default: the paper rig).
model::RotorDescription rig_rotor(const json& req) {
  json mreq = json::object();
  if (req.contains("rotor")) mreq["rotor"] = req.at("rotor");
  else mreq["preset"] = req.value("preset", std::string("paper-rig"));
  return request_rotor(mreq);
}

RigBackend make_rig_backend(const json& req, const model::RotorDescription& rotor, double ts_s) {
  io::SimBackendConfig sc = paper_rig_sim_config(rotor, req.value("noise_rms_m", 0.0), req.value("seed", 1u));
  sc.engine = req.value("engine", std::string("linear")) == "nonlinear" ? io::SimBackendConfig::Engine::kNonlinear
                                                                         : io::SimBackendConfig::Engine::kLinear;
  if (req.value("unbalance_kg_m", 0.0) > 0) {
    const auto m = model::assemble(rotor);
    if (m.disk_nodes.empty()) throw ConfigError("/unbalance_kg_m", "the rotor has no disk to put it on");
    sc.plant.unbalance.push_back({m.disk_nodes.front(), req.at("unbalance_kg_m").get<double>(), 0.0});
  }
  RigBackend b;
  b.udp = req.value("io", std::string("sim")) == "udp";
  if (b.udp) {
    if (!req.contains("peer_port")) throw ConfigError("/peer_port", "required with io = udp");
    io::UdpBackendConfig uc;
    uc.peer_address = req.value("peer_address", std::string("127.0.0.1"));
    uc.peer_port = static_cast<std::uint16_t>(req.at("peer_port").get<int>());
    uc.period_ns = static_cast<std::int64_t>(std::llround(ts_s * 1e9));
    uc.receive_timeout_ns = static_cast<std::int64_t>(req.value("udp_timeout_us", 200.0) * 1e3);
    b.backend = std::make_unique<io::UdpBackend>(uc);
  } else {
    auto sim = std::make_unique<io::SimBackend>(sc);
    b.plant_states = sim->n_states();
    b.backend = std::move(sim);
  }
  return b;
}

/// The request's controller (default: the paper rig's PID), which must run
/// at the loop's sample time.
design::rotor::Controller rig_controller(const json& req, double ts_s) {
  design::rotor::Controller cf;
  if (req.contains("controller")) {
    cf = controller_from_json(req.at("controller"), "/controller");
  } else {
    cf.kind = "pid";
    cf.ts_s = ts_s;
    cf.pid = design::rotor::paper_rig_pid();
  }
  if (std::abs(cf.ts_s - ts_s) > 1e-12)
    throw ConfigError("/controller/ts_s", "the rig runs at " + std::to_string(ts_s) + " s");
  return cf;
}

// The loop's safe controller is the PID part; a PID + state-space
// controller is offered on top and taken over at the first tick, exactly
// as a swap on the running rig (and a trip falls back to the PID).
void configure_loop(loop::ControlLoop& control_loop, const loop::LoopConfig& lc, loop::IoBackend& backend,
                        const design::rotor::Controller& cf) {
  control_loop.configure(lc, backend, design::rotor::rt_controller(design::rotor::pid_part(cf), 1));
  if (cf.state_space && !control_loop.offer_controller(design::rotor::rt_controller(cf, 2)))
    throw ConfigError("/controller", "the loop did not accept the controller");
}

/// The telemetry consumer: off the loop thread, as in the daemon. Keeps the
/// largest sensor displacements and orbit radii after the lift-off transient.
class TelemetryWatch {
 public:
  explicit TelemetryWatch(loop::ControlLoop& control_loop) : loop_(control_loop), thread_([this] { consume(); }) {}
  ~TelemetryWatch() { finish(); }
  TelemetryWatch(const TelemetryWatch&) = delete;
  TelemetryWatch& operator=(const TelemetryWatch&) = delete;

  /// Drains what is left and stops the consumer; the figures are final after it.
  void finish() {
    done_.store(true, std::memory_order_release);
    if (thread_.joinable()) thread_.join();
  }

  std::array<double, 4> max_abs{};    ///< per sensor channel [m]
  std::array<double, 3> max_orbit{};  ///< per monitored plane [m]
  std::uint64_t frames = 0;

 private:
  void consume() {
    std::vector<loop::TelemetryFrame> buf(1024);
    auto drain = [&] {
      while (std::size_t n = loop_.telemetry().pop_bulk(buf.data(), buf.size())) {
        frames += n;
        for (std::size_t i = 0; i < n; ++i) {
          const auto& f = buf[i];
          if (f.t_s < 0.2) continue;  // lift-off transient
          for (int c = 0; c < 4; ++c) max_abs[static_cast<size_t>(c)] = std::max(max_abs[static_cast<size_t>(c)], std::abs(f.displacement_m[static_cast<size_t>(c)]));
          for (int p = 0; p < 3; ++p)
            max_orbit[static_cast<size_t>(p)] = std::max(max_orbit[static_cast<size_t>(p)], std::hypot(f.monitored_m[static_cast<size_t>(2 * p)], f.monitored_m[static_cast<size_t>(2 * p + 1)]));
        }
      }
    };
    while (!done_.load(std::memory_order_acquire)) {
      drain();
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    drain();
  }

  loop::ControlLoop& loop_;
  std::atomic<bool> done_{false};
  std::thread thread_;  // last: starts once the members it uses exist
};

/// The run on the requested clock: real time (with the RT policy asked for)
/// or the virtual clock, as fast as possible.
loop::RunSummary run_on_clock(const json& req, bool realtime, loop::ControlLoop& control_loop, std::int64_t period_ns,
                              std::int64_t n_ticks, loop::LoopStats& stats, const std::atomic<bool>* stop,
                              json& policy) {
  if (realtime) {
    loop::RtPolicyRequest pr;
    pr.cpu = req.value("cpu", -1);
    pr.priority = req.value("priority", 80);
    const auto run = loop::run_realtime(control_loop, period_ns, n_ticks, pr, stats, stop);
    policy = {{"policy", run.policy.policy}, {"priority", run.policy.priority}, {"cpu", run.policy.cpu},
              {"memory_locked", run.policy.memory_locked}, {"summary", run.policy.summary()},
              {"sched_error", run.policy.sched_error}, {"mlock_error", run.policy.mlock_error}};
    return run.summary;
  }
  loop::VirtualClock clock;
  policy = {{"policy", "virtual clock (as fast as possible)"}};
  return loop::run_loop(clock, control_loop, period_ns, n_ticks, stats, stop);
}

}  // namespace

io::SimBackendConfig paper_rig_sim_config(const model::RotorDescription& rotor, double noise_rms_m,
                                          std::uint64_t seed) {
  const auto l = design::rotor::paper_rig_loop();
  io::SimBackendConfig sc;
  sc.rotor = rotor;
  sc.plant.ts_s = l.ts_s;
  sc.chain.amplifier_bandwidth_hz = l.amplifier_bandwidth_hz;
  sc.chain.sensor_bandwidth_hz = l.sensor_bandwidth_hz;
  sc.chain.delay_s = l.computation_delay_samples * l.ts_s;
  sc.chain.noise_rms_m = noise_rms_m;
  sc.chain.noise_seed = seed;
  sc.speed.source = plant::SpeedProfileConfig::Source::kCommand;
  sc.speed.max_accel_rad_s2 = 200.0;
  return sc;
}

json run_rig(const json& req, const std::atomic<bool>* stop) {
  validate_schema("rig_request", req);
  const double seconds = req.value("seconds", 1.0);
  const bool realtime = req.value("mode", std::string("virtual")) == "realtime";
  const model::RotorDescription rotor = rig_rotor(req);
  const auto loop_design = design::rotor::paper_rig_loop();
  const RigBackend rb = make_rig_backend(req, rotor, loop_design.ts_s);
  const double speed_rad_s = rpm_to_rad_s(req.value("speed_rpm", 0.0));
  const design::rotor::Controller cf = rig_controller(req, loop_design.ts_s);

  loop::LoopConfig lc;
  lc.period_ns = static_cast<std::int64_t>(std::llround(loop_design.ts_s * 1e9));
  loop::ControlLoop control_loop;
  configure_loop(control_loop, lc, *rb.backend, cf);
  loop::LoopCommand cmd;
  cmd.levitate = true;
  cmd.speed_command_rad_s = speed_rad_s;
  control_loop.command(cmd);

  const std::int64_t n_ticks = static_cast<std::int64_t>(std::llround(seconds / loop_design.ts_s));
  loop::LoopStats stats;
  TelemetryWatch watch(control_loop);
  json policy;
  const loop::RunSummary summary =
      run_on_clock(req, realtime, control_loop, lc.period_ns, n_ticks, stats, stop, policy);
  watch.finish();
  control_loop.collect_retired();
  const auto st = control_loop.status();
  json out;
  out["mode"] = realtime ? "realtime" : "virtual";
  out["stopped"] = stop != nullptr && stop->load() && summary.ticks_scheduled < n_ticks;
  out["seconds"] = seconds;
  out["ticks_executed"] = summary.ticks_executed;
  out["ticks_scheduled"] = summary.ticks_scheduled;
  out["overruns"] = stats.overruns.load();
  out["missed_periods"] = stats.missed_periods.load();
  out["max_consecutive_overruns"] = stats.max_consecutive_overruns.load();
  out["wake_latency_ns"] = histogram_json(stats.wake_latency_ns);
  out["compute_ns"] = histogram_json(stats.compute_ns);
  out["policy"] = policy;
  out["lifecycle"] = loop::to_string(st.lifecycle);
  out["fault"] = loop::to_string(st.fault_cause);
  out["telemetry"] = {{"frames", watch.frames}, {"dropped", st.telemetry_dropped}};
  const auto& max_abs = watch.max_abs;
  const auto& max_orbit = watch.max_orbit;
  out["max_abs_sensor_um"] = {max_abs[0] * 1e6, max_abs[1] * 1e6, max_abs[2] * 1e6, max_abs[3] * 1e6};
  out["max_orbit_radius_um"] = {{"amb1", max_orbit[0] * 1e6}, {"disk", max_orbit[1] * 1e6}, {"amb2", max_orbit[2] * 1e6}};
  out["io"] = rb.udp ? "udp" : "sim";
  if (!rb.udp) out["plant_states"] = rb.plant_states;
  if (rb.udp) {
    const auto c = static_cast<io::UdpBackend&>(*rb.backend).counters();
    out["udp"] = {{"packets_ok", c.packets_ok}, {"lost", c.lost}, {"reordered", c.reordered},
                  {"bad_crc", c.bad_crc}, {"timeouts", c.timeouts}, {"malformed", c.malformed}};
  }
  out["controller"] = cf.kind;
  out["active_controller_id"] = st.active_controller_id;
  out["swaps"] = st.swaps;
  return out;
}

}  // namespace amb::codec
