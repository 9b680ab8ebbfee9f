// Benchmarks of the 10 kHz loop's building blocks.
//
// - BM_ControllerStep_*: compute time of one controller step on the 4 bearing
//   channels: PID alone, 6-state state-space alone, and the paper's PID + 6-state
//   parallel controller (the per-tick budget that matters, 100 us at 10 kHz).
// - BM_LoopTick_PidPlusSs6_TrivialPlant: one whole ControlLoop tick (command
//   check, interlocks, PID + 6-state SS, I/O through the virtual backend,
//   telemetry push) against a trivial plant (a first-order lag per axis; the
//   full flexible-rotor plant comes later from rt/plant).
// - BM_LoopWakeLatency: the loop-latency hook. Runs the real-time driver
//   (MonotonicClock, clock_nanosleep to absolute deadlines) for 2000 ticks at
//   10 kHz per iteration and reports wake-latency p50/p99/max and overruns as
//   counters; the RT policy obtained is in the label. Manual time = the
//   wall time of the run, so it is ~0.2 s per iteration by construction.
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <vector>

#include "rt/control/controller.hpp"
#include "rt/loop/loop.hpp"

namespace {

using amb::DiscreteStateSpace;
using amb::Mat;
using amb::control::AxisVector;
using amb::control::Controller;

amb::control::PidConfig bench_pid() {
  amb::control::PidConfig cfg;
  cfg.ts_s = 1e-4;
  for (auto& a : cfg.axis) {
    a.kp_A_per_m = 8000.0;
    a.ki_A_per_m_s = 2.4e5;
    a.kd_A_s_per_m = 17.0;
    a.derivative_cutoff_hz = 2000.0;
    a.u_min_A = -2.5;
    a.u_max_A = 2.5;
  }
  return cfg;
}

// A stable 6-state, 4x4 controller with full matrices (no structure to exploit).
DiscreteStateSpace bench_ss6() {
  DiscreteStateSpace ss;
  ss.A = Mat::Zero(6, 6);
  ss.B = Mat::Zero(6, 4);
  ss.C = Mat::Zero(4, 6);
  ss.D = Mat::Zero(4, 4);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) ss.A(i, j) = (i == j ? 0.5 : 0.02 * std::sin(1.0 + i + 3 * j));
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 4; ++j) ss.B(i, j) = std::cos(0.3 * i + j);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 6; ++j) ss.C(i, j) = -50.0 * std::sin(0.7 * i + j);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) ss.D(i, j) = (i == j ? -100.0 : 5.0);
  ss.ts_s = 1e-4;
  return ss;
}

amb::control::OutputLimits bench_limits() {
  amb::control::OutputLimits l;
  l.u_min_A.setConstant(-2.5);
  l.u_max_A.setConstant(2.5);
  return l;
}

// Measurements precomputed so that sin/cos do not pollute the step timing.
void run_controller(benchmark::State& state, Controller c) {
  constexpr std::size_t kN = 1024;
  std::vector<AxisVector> ys(kN);
  for (std::size_t k = 0; k < kN; ++k) {
    const double t = static_cast<double>(k) * 1e-4;
    ys[k] << 1e-5 * std::sin(300 * t), 2e-5 * std::cos(170 * t), -1e-5 * std::sin(90 * t), 3e-6;
  }
  AxisVector u;
  std::size_t k = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(amb::control::controller_step(c, ys[k++ & (kN - 1)], u));
    benchmark::DoNotOptimize(u.data());
  }
}

void BM_ControllerStep_Pid(benchmark::State& state) {
  run_controller(state, amb::control::make_pid_controller(1, bench_pid()));
}
void BM_ControllerStep_Ss6(benchmark::State& state) {
  run_controller(state, amb::control::make_state_space_controller(2, bench_ss6(), bench_limits()));
}
void BM_ControllerStep_PidPlusSs6(benchmark::State& state) {
  run_controller(state, amb::control::make_parallel_controller(3, bench_pid(), bench_ss6(), bench_limits()));
}
BENCHMARK(BM_ControllerStep_Pid);
BENCHMARK(BM_ControllerStep_Ss6);
BENCHMARK(BM_ControllerStep_PidPlusSs6);

// Trivial stable plant: x' = -x/tau + g i per axis, exact ZOH step. Enough to
// exercise the I/O path with realistic-looking numbers, not a rotor model.
class TrivialPlant final : public amb::loop::IoBackend {
 public:
  amb::control::StepStatus read_sensors(double, amb::loop::SensorFrame& out) noexcept override {
    for (std::size_t i = 0; i < 4; ++i) {
      out.displacement_m[i] = x_[i];
      out.current_A[i] = i_[i];
    }
    return amb::control::StepStatus::kOk;
  }
  amb::control::StepStatus write_currents(double, const amb::loop::CurrentFrame& in) noexcept override {
    for (std::size_t k = 0; k < 4; ++k) {
      i_[k] = in.current_A[k];
      x_[k] = kA * x_[k] + (1.0 - kA) * 1e-5 * i_[k] + 1e-7;
    }
    return amb::control::StepStatus::kOk;
  }

 private:
  static constexpr double kA = 0.999;  // exp(-T/tau), tau = 0.1 s
  std::array<double, 4> x_{}, i_{};
};

void BM_LoopTick_PidPlusSs6_TrivialPlant(benchmark::State& state) {
  TrivialPlant plant;
  amb::loop::ControlLoop loop;
  amb::loop::LoopConfig cfg;
  cfg.telemetry_capacity = 1024;  // fills and then drops: the push cost stays in the measurement
  loop.configure(cfg, plant, std::make_unique<Controller>(amb::control::make_pid_controller(100, bench_pid())));
  loop.offer_controller(
      std::make_unique<Controller>(amb::control::make_parallel_controller(3, bench_pid(), bench_ss6(), bench_limits())));
  amb::loop::LoopCommand cmd;
  cmd.levitate = true;
  loop.command(cmd);
  std::int64_t k = 0;
  for (auto _ : state) {
    loop.tick(amb::loop::TickTiming{k, k * 100'000, 0, false});
    ++k;
  }
  state.counters["faulted"] = loop.status().lifecycle == amb::loop::LifecycleState::kFault ? 1 : 0;
  state.counters["controller_id"] = loop.status().active_controller_id;
}
BENCHMARK(BM_LoopTick_PidPlusSs6_TrivialPlant);

// Loop-latency hook: a body that only burns the PID + SS step, run by the
// real-time driver.
struct ControllerOnlyBody {
  Controller c = amb::control::make_parallel_controller(3, bench_pid(), bench_ss6(), bench_limits());
  AxisVector y = AxisVector::Constant(1e-6), u;
  void tick(const amb::loop::TickTiming&) noexcept { amb::control::controller_step(c, y, u); }
};

void BM_LoopWakeLatency(benchmark::State& state) {
  ControllerOnlyBody body;
  amb::loop::RtPolicyRequest req;
  req.priority = 80;
  std::string policy;
  double p50 = 0, p99 = 0, mx = 0, overruns = 0, compute_p50 = 0;
  for (auto _ : state) {
    amb::loop::LoopStats stats;
    const auto t0 = amb::loop::monotonic_now_ns();
    const auto run = amb::loop::run_realtime(body, 100'000, 2000, req, stats);
    state.SetIterationTime(static_cast<double>(amb::loop::monotonic_now_ns() - t0) * 1e-9);
    policy = run.policy.summary();
    p50 = static_cast<double>(stats.wake_latency_ns.percentile(0.5));
    p99 = static_cast<double>(stats.wake_latency_ns.percentile(0.99));
    mx = static_cast<double>(stats.wake_latency_ns.max());
    overruns = static_cast<double>(stats.overruns.load());
    compute_p50 = static_cast<double>(stats.compute_ns.percentile(0.5));
  }
  state.counters["wake_p50_ns"] = p50;
  state.counters["wake_p99_ns"] = p99;
  state.counters["wake_max_ns"] = mx;
  state.counters["overruns"] = overruns;
  state.counters["compute_p50_ns"] = compute_p50;
  state.SetLabel(policy);
}
BENCHMARK(BM_LoopWakeLatency)->UseManualTime()->Iterations(3)->Unit(benchmark::kMillisecond);

}  // namespace
