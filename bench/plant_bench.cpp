// Cost of one linear-engine tick on the paper rig (2 kHz cutoff: 9 modes per
// plane, both planes, gyroscopic coupling through the speed table).
//   amb_bench --benchmark_filter=Plant --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// Needs amb_plant on the amb_bench link line.
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>

#include "numerics/model/fem.hpp"
#include "numerics/model/presets.hpp"
#include "rt/plant/linear_plant.hpp"

namespace {

using namespace amb;
using namespace amb::plant;

void run(benchmark::State& state, SpeedLookup lookup, bool chain) {
  static const model::FemModel fem = model::assemble(model::paper_rig());
  PlantOptions o;
  o.lookup = lookup;
  o.unbalance = {{fem.disk_nodes[0], 2e-6, 0.0}};
  if (chain) {
    o.amplifier_bandwidth_hz = 2000;
    o.sensor_bandwidth_hz = 10000;
    o.input_delay_fraction = 0.5;
  }
  LinearPlant p;
  p.configure(rotor_modal_system(fem, 2000.0, true), o);
  PlantInput in;
  PlantOutput out;
  // The open-loop plant is unstable: levitate it with the tests' discrete PD
  // (kp ki - kx = 1e5 N/m, kd ki = 100 N s/m, derivative filter 1.5 kHz);
  // step() refuses non-finite input, which the bench checks below.
  const double kp = (1e5 + fem.amb_kx_n_m[0]) / fem.amb_ki_n_a[0], kd = 100.0 / fem.amb_ki_n_a[0];
  const double a = std::exp(-2 * kPi * 1500.0 * o.ts_s);
  std::array<double, 4> v{}, y_prev{};
  double speed = 500.0;
  std::int64_t errors = 0;
  for (auto _ : state) {
    in.speed_start_rad_s = speed;
    speed += 1e-3;  // slow run-up: the table position moves
    in.speed_end_rad_s = speed;
    in.previous_current_A = in.current_A;
    for (size_t c = 0; c < 4; ++c) {
      v[c] = a * v[c] + (1 - a) * (out.sensor_m[c] - y_prev[c]) / o.ts_s;
      y_prev[c] = out.sensor_m[c];
      in.current_A[c] = -(kp * out.sensor_m[c] + kd * v[c]);
    }
    const StepStatus st = p.step(in);
    errors += control::is_error(st) ? 1 : 0;
    p.output(out);
    benchmark::DoNotOptimize(out);
    if (speed > 1000.0) {
      speed = 500.0;
      p.reset();
    }
  }
  if (errors > 0) state.SkipWithError("step() failed (non-finite state)");
  state.counters["states"] = p.n_states();
  state.counters["table_cols"] = p.n_table_columns();
}

void BM_PlantStepLinearInterp(benchmark::State& s) { run(s, SpeedLookup::kLinear, false); }
void BM_PlantStepNearest(benchmark::State& s) { run(s, SpeedLookup::kNearest, false); }
void BM_PlantStepLinearInterpFullChain(benchmark::State& s) { run(s, SpeedLookup::kLinear, true); }
BENCHMARK(BM_PlantStepLinearInterp);
BENCHMARK(BM_PlantStepNearest);
BENCHMARK(BM_PlantStepLinearInterpFullChain);

}  // namespace
