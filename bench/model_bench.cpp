// Model-core benchmarks: modal analysis and a 101-speed Campbell diagram of a
// 50-element rotor (the paper rig's geometry meshed with 50 shaft elements
// before the feature splits).
#include <benchmark/benchmark.h>

#include "numerics/model/analysis.hpp"
#include "numerics/model/fem.hpp"
#include "numerics/model/presets.hpp"

namespace {

amb::model::FemModel fifty_element_rotor() {
  auto r = amb::model::paper_rig();
  r.sections[0].elements = 48;  // + splits at the feature positions -> 50 elements
  return amb::model::assemble(r);
}

void BM_Assemble(benchmark::State& st) {
  auto r = amb::model::paper_rig();
  r.sections[0].elements = 48;
  for (auto _ : st) benchmark::DoNotOptimize(amb::model::assemble(r));
}
BENCHMARK(BM_Assemble)->Unit(benchmark::kMillisecond);

void BM_PlanarModes(benchmark::State& st) {
  const auto m = fifty_element_rotor();
  st.counters["elements"] = static_cast<double>(m.elements.size());
  for (auto _ : st) benchmark::DoNotOptimize(amb::model::planar_modes(m, amb::model::Boundary::kSupported));
}
BENCHMARK(BM_PlanarModes)->Unit(benchmark::kMillisecond);

void BM_DampedModesFull(benchmark::State& st) {
  const auto m = fifty_element_rotor();
  for (auto _ : st)
    benchmark::DoNotOptimize(amb::model::damped_modes(m, amb::model::Boundary::kSupported, 500.0, 16));
}
BENCHMARK(BM_DampedModesFull)->Unit(benchmark::kMillisecond);

// The figure: modal analysis + a 101-speed Campbell diagram.
void BM_ModalPlusCampbell101(benchmark::State& st) {
  const auto m = fifty_element_rotor();
  std::vector<double> speeds(101);
  for (int k = 0; k < 101; ++k) speeds[static_cast<size_t>(k)] = 100.0 * k;
  const int basis = static_cast<int>(st.range(0));
  for (auto _ : st) {
    benchmark::DoNotOptimize(amb::model::planar_modes(m, amb::model::Boundary::kSupported));
    benchmark::DoNotOptimize(amb::model::campbell(m, amb::model::Boundary::kSupported, speeds, 8, basis));
  }
  st.counters["basis_modes_per_plane"] = basis;
}
BENCHMARK(BM_ModalPlusCampbell101)->Arg(24)->Arg(0)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
