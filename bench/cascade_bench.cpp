// The cascade's cost per run-up second: the full spectra of one second of
// telemetry at 10 kHz, 3 planes, cut into tracking blocks of N samples (the
// tracker's blocks: 500 = 50 ms, the default block_s; 2,400 = 0.24 s, what the
// dashboard's run-ups close at ~6,000 rpm; 2,401 has prime factors 7^4, a
// slower mixed-radix case). One iteration = one run-up second.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "numerics/campaign/full_spectrum.hpp"

namespace {

void BM_CascadePerRunupSecond(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const double fs = 10000.0;
  std::vector<double> x(static_cast<size_t>(n)), y(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double t = i / fs;
    x[static_cast<size_t>(i)] = 1e-5 * std::cos(2 * 3.14159265358979 * 80 * t) + 1e-7 * std::sin(7e3 * t);
    y[static_cast<size_t>(i)] = 1e-5 * std::sin(2 * 3.14159265358979 * 80 * t);
  }
  const int blocks = static_cast<int>(std::ceil(fs / n));
  for (auto _ : state) {
    for (int b = 0; b < blocks; ++b)
      for (int p = 0; p < 3; ++p) benchmark::DoNotOptimize(amb::campaign::full_spectrum(x, y, fs, 1000.0));
  }
  state.counters["blocks_per_s"] = blocks;
}
BENCHMARK(BM_CascadePerRunupSecond)->Arg(500)->Arg(2400)->Arg(2401)->Unit(benchmark::kMicrosecond);

}  // namespace
