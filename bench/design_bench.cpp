// The whole control-design chain on synthetic stable modal plants (2 inputs,
// 2 outputs): modal form, balancing, LQR, Kalman, SPA reduction to 6 states,
// Tustin discretisation, and the loop checks (closed-loop poles, margins,
// ISO 14839-3 sensitivity on an 800-point grid) against the ZOH plant with
// one sample of computation delay. Target: ~2.6 ms (20 states) and ~4.4 ms
// (40 states), ten times faster than the Octave reference script.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>

#include "numerics/design/checks.hpp"
#include "numerics/design/discretize.hpp"
#include "numerics/design/lqg.hpp"

namespace {

using amb::Mat;
using amb::StateSpace;

/// Stable 2x2 plant with n_modes lightly damped modes 8 Hz .. 1.2 kHz in
/// physical [q; q'] coordinates (badly scaled like a FEM model).
StateSpace synthetic_plant(int n_modes, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> nd(0.0, 1.0);
  std::uniform_real_distribution<double> ud(0.0, 1.0);
  const int n = 2 * n_modes, m = n_modes;
  Mat A = Mat::Zero(n, n), B = Mat::Zero(n, 2), C = Mat::Zero(2, n);
  for (int i = 0; i < m; ++i) {
    const double t = m > 1 ? static_cast<double>(i) / (m - 1) : 0.0;
    const double w = 2 * amb::kPi * 8.0 * std::pow(1200.0 / 8.0, t);
    const double z = 0.05 * std::pow(0.003 / 0.05, t);
    A(i, m + i) = 1.0;
    A(m + i, i) = -w * w;
    A(m + i, m + i) = -2 * z * w;
    for (int j = 0; j < 2; ++j) B(m + i, j) = nd(gen) * std::pow(10.0, 3 * ud(gen));
    for (int k = 0; k < 2; ++k) C(k, i) = nd(gen) * std::pow(10.0, -2 * ud(gen));
  }
  Mat Phi = Mat::Identity(m, m);
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) Phi(i, j) += 0.3 * nd(gen);
  Mat T = Mat::Zero(n, n);
  T.topLeftCorner(m, m) = Phi;
  T.bottomRightCorner(m, m) = Phi;
  const Mat Ti = T.inverse();
  return StateSpace{T * A * Ti, T * B, C * Ti, Mat::Zero(2, 2), {}, {}};
}

amb::design::LqgSpec table2_spec() {
  amb::design::LqgSpec s;
  s.q_mod = {Mat::Constant(2, 2, 150), Mat::Constant(2, 2, 50), Mat::Constant(2, 2, 50)};
  s.q_default = Mat::Constant(2, 2, 0.2);
  s.r = 0.1 * Mat::Identity(2, 2);
  s.re = 0.05 * Mat::Identity(2, 2);
  s.reduced_order = 6;
  s.ts_s = 1e-4;
  s.prewarp_rad_s = 2 * amb::kPi * 75.0;
  return s;
}

void BM_DesignChain(benchmark::State& state) {
  const auto plant = synthetic_plant(static_cast<int>(state.range(0)) / 2, 7);
  const auto spec = table2_spec();
  amb::design::CheckOptions opts;
  opts.n_grid = 800;
  for (auto _ : state) {
    const auto lqg = amb::design::design_lqg(plant, spec);
    const auto pd = amb::design::c2d_zoh_delay(plant, spec.ts_s, spec.ts_s);
    const auto chk = amb::design::check_loop(pd, lqg.controller_discrete, opts);
    benchmark::DoNotOptimize(chk.stability.max_modulus);
  }
}
BENCHMARK(BM_DesignChain)->Arg(20)->Arg(40)->Unit(benchmark::kMillisecond);

void BM_LqgOnly(benchmark::State& state) {
  const auto plant = synthetic_plant(static_cast<int>(state.range(0)) / 2, 7);
  const auto spec = table2_spec();
  for (auto _ : state) {
    const auto lqg = amb::design::design_lqg(plant, spec);
    benchmark::DoNotOptimize(lqg.K.data());
  }
}
BENCHMARK(BM_LqgOnly)->Arg(20)->Arg(40)->Unit(benchmark::kMillisecond);

void BM_ChecksOnly(benchmark::State& state) {
  const auto plant = synthetic_plant(static_cast<int>(state.range(0)) / 2, 7);
  const auto spec = table2_spec();
  const auto lqg = amb::design::design_lqg(plant, spec);
  const auto pd = amb::design::c2d_zoh_delay(plant, spec.ts_s, spec.ts_s);
  amb::design::CheckOptions opts;
  opts.n_grid = 800;
  for (auto _ : state) {
    const auto chk = amb::design::check_loop(pd, lqg.controller_discrete, opts);
    benchmark::DoNotOptimize(chk.stability.max_modulus);
  }
}
BENCHMARK(BM_ChecksOnly)->Arg(20)->Arg(40)->Unit(benchmark::kMillisecond);

}  // namespace
