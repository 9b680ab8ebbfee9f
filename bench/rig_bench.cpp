// The whole 10 kHz tick on the simulated paper rig: SimBackend (linear
// pseudo-modal plant with gyroscopics, unbalance, amplifier and sensor lags,
// one sample of delay) + PID + a 6-state LQG per plane (12 states for both
// planes) in parallel + interlocks + telemetry push. As fast as possible.
#include <benchmark/benchmark.h>

#include "numerics/design/rotor/controller.hpp"
#include "numerics/design/rotor/paper_lqg.hpp"
#include "rt/io/sim_backend.hpp"
#include "rt/loop/loop.hpp"
#include "numerics/model/fem.hpp"
#include "numerics/model/presets.hpp"
#include "app/codec/rig_command.hpp"

namespace {

using namespace amb;

struct Bench {
  io::SimBackend backend;
  loop::ControlLoop control_loop;
  std::int64_t k = 0;
  std::vector<loop::TelemetryFrame> sink = std::vector<loop::TelemetryFrame>(4096);

  static io::SimBackendConfig config() {
    io::SimBackendConfig sc = codec::paper_rig_sim_config(model::paper_rig());
    sc.plant.unbalance.push_back({model::assemble(sc.rotor).disk_nodes.front(), 1e-5, 0.0});
    return sc;
  }

  explicit Bench(bool with_lqg) : backend(config()) {
    design::rotor::Controller f;
    f.kind = "pid";
    f.ts_s = 1e-4;
    f.pid = design::rotor::paper_rig_pid();
    if (with_lqg) {
      const auto m = model::assemble(model::paper_rig());
      const auto l = design::rotor::paper_rig_loop();
      design::rotor::RotorLqgOptions o;
      o.preset = design::rotor::LqgPreset::kLqg1;
      const auto d = design::rotor::design_rotor_lqg(design::rotor::plane_plant(m, l), f.pid, o, l);
      f.kind = "pid+lqg";
      f.state_space = d.lqg.controller_discrete;
    }
    control_loop.configure(loop::LoopConfig{}, backend, design::rotor::rt_controller(design::rotor::pid_part(f), 1));
    if (f.state_space) control_loop.offer_controller(design::rotor::rt_controller(f, 2));
    loop::LoopCommand c;
    c.levitate = true;
    c.speed_command_rad_s = 100.0;
    control_loop.command(c);
  }
  void tick() {
    control_loop.tick(loop::TickTiming{k, k * 100'000, 0, false});
    ++k;
    if ((k & 1023) == 0) control_loop.telemetry().pop_bulk(sink.data(), sink.size());
  }
};

void BM_RigTick(benchmark::State& st) {
  Bench b(st.range(0) != 0);
  for (int i = 0; i < 2000; ++i) b.tick();  // lift-off
  for (auto _ : st) b.tick();
  st.counters["plant_states"] = b.backend.n_states();
  st.counters["controller_id"] = b.control_loop.status().active_controller_id;
  st.counters["ticks_per_s"] = benchmark::Counter(static_cast<double>(st.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RigTick)->Arg(0)->Arg(1)->ArgNames({"lqg"})->Unit(benchmark::kNanosecond);

}  // namespace
