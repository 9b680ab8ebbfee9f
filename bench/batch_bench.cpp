// Per-tick cost of the simulated paper rig's plant and whole tick on the three
// paths (issue 18), at standstill (an FRF campaign's speed), the rig of the
// campaigns: paper_rig_sim_config (amplifier and sensor lags, one sample of
// delay: 44 states), PID-levitated.
//  - BM_PlantTickDense: LinearPlant::step + output (one experiment, O(n^2));
//  - BM_PlantTickModal/lanes:L/isa:I: ModalPlant::step for L lanes + reading
//    each lane's outputs; the counter ns_per_lane_tick is the cost per
//    experiment-tick (isa 0 generic, 1 AVX2 + FMA);
//  - BM_RigTickBatched/lanes:L: the whole tick of L ControlLoops (PID,
//    interlocks, telemetry) on one SimBatch, per experiment-tick in
//    ns_per_lane_tick; compare with BM_RigTick (rig_bench.cpp), the live
//    single-experiment tick, which is unchanged.
#include <benchmark/benchmark.h>

#include <cmath>

#include "app/codec/rig_command.hpp"
#include "numerics/campaign/batch_session.hpp"
#include "numerics/design/rotor/controller.hpp"
#include "numerics/design/rotor/rotor_plant.hpp"
#include "numerics/model/presets.hpp"
#include "rt/io/sim_batch.hpp"

namespace {

using namespace amb;

io::SimBackendConfig rig_config() {
  io::SimBackendConfig sc = codec::paper_rig_sim_config(model::paper_rig(), 0.5e-6, 3);
  sc.plant.max_speed_rpm = 25;
  return sc;
}

// The tests' decentralised PD (kp ki - kx = 1e5 N/m, kd ki = 100 N s/m).
struct Pd {
  double kp = 0, kd = 0, a = 0;
  std::array<double, 4> v{}, y_prev{};
  Pd() {
    const auto fem = model::assemble(model::paper_rig());
    kp = (1e5 + fem.amb_kx_n_m[0]) / fem.amb_ki_n_a[0];
    kd = 100.0 / fem.amb_ki_n_a[0];
    a = std::exp(-2 * kPi * 1500.0 * 1e-4);
  }
  void step(const std::array<double, 4>& y, std::array<double, 4>& u) {
    for (size_t c = 0; c < 4; ++c) {
      v[c] = a * v[c] + (1 - a) * (y[c] - y_prev[c]) / 1e-4;
      y_prev[c] = y[c];
      u[c] = -(kp * y[c] + kd * v[c]) + (c == 0 ? 0.05 : 0.0);
    }
  }
};

void BM_PlantTickDense(benchmark::State& state) {
  const io::SimBatch batch(rig_config(), 1);  // its dense plant: the one SimBackend steps
  plant::LinearPlant p = batch.dense_plant();
  plant::PlantInput in;
  plant::PlantOutput out;
  Pd pd;
  std::int64_t k = 0, errors = 0;
  for (auto _ : state) {
    in.previous_current_A = in.current_A;
    pd.step(out.sensor_m, in.current_A);
    errors += control::is_error(p.step(in)) ? 1 : 0;
    p.output(out);
    if ((++k & 4095) == 0) p.reset();  // the PD does not stabilise this rig's lags: keep the state finite
  }
  if (errors > 0) state.SkipWithError("step() failed");
  state.counters["states"] = p.n_states();
  state.counters["ns_per_lane_tick"] = benchmark::Counter(static_cast<double>(state.iterations()) * 1e-9,
                                                          benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_PlantTickDense);

void BM_PlantTickModal(benchmark::State& state) {
  const int lanes = static_cast<int>(state.range(0));
  const auto isa = state.range(1) == 1 ? plant::KernelIsa::kAvx2 : plant::KernelIsa::kGeneric;
  if (isa == plant::KernelIsa::kAvx2 && !plant::cpu_has_avx2_fma()) {
    state.SkipWithError("no AVX2 + FMA");
    return;
  }
  const io::SimBatch batch(rig_config(), 1);
  plant::ModalPlant m;
  m.configure(batch.dense_plant(), 0.0, lanes, isa);
  std::vector<Pd> pd(static_cast<size_t>(lanes));
  std::vector<std::array<double, 4>> u(static_cast<size_t>(lanes)), prev(static_cast<size_t>(lanes));
  std::int64_t k = 0, errors = 0;
  for (auto _ : state) {
    if ((++k & 4095) == 0) m.reset();
    for (int b = 0; b < lanes; ++b) {
      std::array<double, 4> y{};
      for (int c = 0; c < 4; ++c) y[static_cast<size_t>(c)] = m.sensor(b, c);
      prev[static_cast<size_t>(b)] = u[static_cast<size_t>(b)];
      pd[static_cast<size_t>(b)].step(y, u[static_cast<size_t>(b)]);
      m.set_current(b, u[static_cast<size_t>(b)], prev[static_cast<size_t>(b)]);
    }
    errors += control::is_error(m.step()) ? 1 : 0;
  }
  if (errors > 0) state.SkipWithError("step() failed");
  state.counters["states"] = m.n_states();
  state.counters["ns_per_lane_tick"] = benchmark::Counter(static_cast<double>(state.iterations() * lanes) * 1e-9,
                                                          benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_PlantTickModal)->ArgsProduct({{1, 4, 8, 16}, {0, 1}})->ArgNames({"lanes", "isa"});

void BM_RigTickBatched(benchmark::State& state) {
  const int lanes = static_cast<int>(state.range(0));
  campaign::SimRig r;
  r.backend = rig_config();
  design::rotor::Controller pid;
  pid.kind = "pid";
  pid.pid = design::rotor::paper_rig_pid();
  r.safe_controller = [pid] { return design::rotor::rt_controller(pid, 1); };
  campaign::BatchSession s(r, lanes);
  s.run(2000, [](int, const loop::TelemetryFrame&) {});  // lift-off
  std::int64_t ticks = 0;
  for (auto _ : state) {
    s.run(1024, [](int, const loop::TelemetryFrame& f) { benchmark::DoNotOptimize(f.displacement_m[0]); });
    ticks += 1024;
  }
  state.counters["ns_per_lane_tick"] = benchmark::Counter(static_cast<double>(ticks * lanes) * 1e-9,
                                                          benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_RigTickBatched)->Arg(1)->Arg(8)->ArgNames({"lanes"})->Unit(benchmark::kMicrosecond);

}  // namespace
