// The campaigns on the simulated paper rig, as fast as possible (virtual
// clock, all cores for the FRF campaign):
//  - BM_FrfPoint: one stepped-sine point (4 experiments, 56,000 ticks);
//  - BM_FrfCampaignDefault: the paper's full campaign (800 points, 44.8 M
//    ticks, 74.7 min of rig time), batched (lanes:0) and dense (lanes:1);
//    issue 18's goal: a real-time factor (counter rtf) of 1,000;
//  - BM_Runup60s: a 60 s run-up to 10,000 rpm (600,000 ticks + settle/dwell),
//    issue 18's goal: rtf >= 100;
//  - BM_ValidationFit: the kx/ki/delay fit to a 40-point measured FRF;
//  - BM_FrfMethodAccuracy: stepped sine vs multisine at the same noise over
//    the same band: rig time and RMS error against the exact FRF, reported
//    as counters; "equal accuracy" rig time = rig time x (error / reference
//    error)^2, since the noise error falls as 1/sqrt(record length).
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include "numerics/campaign/frf_campaign.hpp"
#include "numerics/campaign/rig_validation.hpp"
#include "numerics/campaign/runup.hpp"
#include "numerics/design/rotor/controller.hpp"
#include "numerics/design/rotor/rotor_plant.hpp"
#include "numerics/ident/excitation.hpp"
#include "numerics/model/fem.hpp"
#include "numerics/model/presets.hpp"
#include "app/codec/rig_command.hpp"

namespace {

using namespace amb;

campaign::SimRig paper_rig(double noise = 0.0) {
  campaign::SimRig r;
  r.backend = codec::paper_rig_sim_config(model::paper_rig(), noise, 3);
  r.backend.plant.max_speed_rpm = 25;
  design::rotor::Controller pid;
  pid.kind = "pid";
  pid.pid = design::rotor::paper_rig_pid();
  r.safe_controller = [pid] { return design::rotor::rt_controller(pid, 1); };
  return r;
}

void BM_FrfPoint(benchmark::State& state) {
  const auto rig = paper_rig();
  campaign::FrfCampaignConfig c;
  c.frequencies_hz = {75.0};
  c.threads = 1;
  c.lanes = 1;  // one point: the dense single-experiment path
  for (auto _ : state) benchmark::DoNotOptimize(campaign::run_frf_campaign(rig, c));
  state.counters["ticks"] = 56000;
}
BENCHMARK(BM_FrfPoint)->Unit(benchmark::kMillisecond);

// lanes:0 is the default (batched, 8 points per modal plant step), lanes:1
// the dense single-experiment path (one RigSession per point) it replaced.
// rtf = rig time / wall time (the real-time factor). On a shared host the
// workers get less than the cores, so also: cpu_s = the process's CPU time
// (all threads) and rtf_per_core = rig time / cpu_s; on an idle host with
// `threads` cores rtf approaches threads x rtf_per_core.
double process_cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

void BM_FrfCampaignDefault(benchmark::State& state) {
  const auto rig = paper_rig(0.5e-6);
  campaign::FrfCampaignConfig c;
  c.frequencies_hz = ident::frequency_grid(0.9, 721, 800, ident::Spacing::kLog);
  c.lanes = static_cast<int>(state.range(0));
  double rig_time = 0, cpu_s = 0;
  int threads = 0;
  for (auto _ : state) {
    const double cpu0 = process_cpu_s();
    const auto r = campaign::run_frf_campaign(rig, c);
    cpu_s += process_cpu_s() - cpu0;
    rig_time = r.rig_time_s;
    threads = r.threads;
  }
  state.counters["cpu_s"] = cpu_s / static_cast<double>(state.iterations());
  state.counters["rtf_per_core"] = rig_time * static_cast<double>(state.iterations()) / cpu_s;
  state.counters["rig_time_s"] = rig_time;
  state.counters["threads"] = threads;
  state.counters["rtf"] = benchmark::Counter(rig_time * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_FrfCampaignDefault)->Arg(0)->Arg(1)->ArgNames({"lanes"})->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

void BM_Runup60s(benchmark::State& state) {
  campaign::SimRig rig = paper_rig();
  rig.backend.plant.max_speed_rpm = 10500;
  rig.backend.plant.unbalance.push_back({model::assemble(rig.backend.rotor).disk_nodes.front(), 1e-5, 0.0});
  campaign::RunupConfig c;  // 10,000 rpm in 60 s
  double rig_time = 0;
  for (auto _ : state) rig_time = campaign::run_runup(rig, c).rig_time_s;
  state.counters["rig_time_s"] = rig_time;
  state.counters["rtf"] = benchmark::Counter(rig_time * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Runup60s)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ValidationFit(benchmark::State& state) {
  campaign::SimRig truth = paper_rig(0.5e-6);
  truth.backend.chain.kx_scale = 1.12;
  truth.backend.chain.ki_scale = 0.93;
  truth.backend.chain.delay_s = 150e-6;
  campaign::FrfCampaignConfig c;
  c.frequencies_hz = ident::frequency_grid(0.9, 721, 40, ident::Spacing::kLog);
  const auto measured = campaign::to_frf_data(campaign::run_frf_campaign(truth, c).points);
  const auto nominal = codec::paper_rig_sim_config(model::paper_rig());
  int evals = 0;
  for (auto _ : state) evals = campaign::validate_rig_model(nominal, measured).fit.evaluations;
  state.counters["evaluations"] = evals;
}
BENCHMARK(BM_ValidationFit)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

void BM_FrfMethodAccuracy(benchmark::State& state) {
  const bool multisine = state.range(0) == 1;
  const auto rig = paper_rig(0.5e-6);
  campaign::FrfCampaignConfig c;
  c.frequencies_hz = ident::frequency_grid(2, 700, 100, ident::Spacing::kLog);
  if (multisine) {
    c.method = campaign::FrfCampaignConfig::Method::kMultisine;
    c.multisine_records = 4;
  }
  const io::SimBackend backend(rig.backend);
  double err = 0, rig_time = 0;
  for (auto _ : state) {
    const auto r = campaign::run_frf_campaign(rig, c);
    rig_time = r.rig_time_s;
    double s = 0;
    for (const auto& p : r.points) {
      const CMat g = backend.current_to_sensor_frf(p.frequency_hz, 0.0);
      s += (p.G - g).squaredNorm() / g.squaredNorm();
    }
    err = std::sqrt(s / static_cast<double>(r.points.size()));
  }
  state.counters["rig_time_s"] = rig_time;
  state.counters["rms_rel_error"] = err;
  state.counters["points"] = static_cast<double>(c.frequencies_hz.size());
}
BENCHMARK(BM_FrfMethodAccuracy)->Arg(0)->Arg(1)->ArgNames({"multisine"})->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

}  // namespace
