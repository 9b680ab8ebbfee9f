// The LQG design chain of bench/octave_chain.m (GNU Octave + control, SLICOT
// underneath), step for step with the project's functions, on the plants that
// script wrote: side-by-side timing and accuracy (issue 14). Run both with
// bench/octave_compare.sh, which prints the Octave / project ratio per size.
//
// Registered only when AMB_OCTAVE_DIR names the script's output folder
// (plant_N.json, octave_N.json); one benchmark per plant found. The chain:
//   K = lqr(A, B, C'C, 0.1 I); L = lqe(A, I, C, 150 I, 0.05 I);
//   Kc = (A - B K - L C, L, -K, 0); a 50-point frequency response of plant
//   and controller; Gramians and Hankel singular values of both; balanced
//   truncation and singular-perturbation reduction of Kc to 6 states, their
//   DC gains and H-infinity errors.
// Counters: K_rel_err and L_rel_err = ||X - X_octave||_F / ||X_octave||_F
// against Octave's lqr / lqe, K_schur_rel_err and L_schur_rel_err against
// Octave's Schur-method solutions (the script's check, outside its timing),
// the project's relative Riccati residuals, octave_median_ms from the file.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "numerics/design/balance.hpp"
#include "numerics/design/interconnect.hpp"
#include "numerics/design/lqr.hpp"
#include "numerics/design/lyapunov.hpp"

namespace {

using amb::Mat;
using amb::StateSpace;
using nlohmann::json;

Mat matrix(const json& j) {
  const auto rows = static_cast<Eigen::Index>(j.size());
  const auto cols = rows > 0 ? static_cast<Eigen::Index>(j[0].size()) : 0;
  Mat m(rows, cols);
  for (Eigen::Index r = 0; r < rows; ++r)
    for (Eigen::Index c = 0; c < cols; ++c) m(r, c) = j[static_cast<size_t>(r)][static_cast<size_t>(c)].get<double>();
  return m;
}

json read(const std::filesystem::path& p) {
  std::ifstream f(p);
  return json::parse(f);
}

/// Wall time of each step of the last run [ms], as the script's last_run_steps_s.
struct StepTimes {
  double lqr = 0, kalman = 0, lqg_freqresp = 0, gramians_hsv = 0, reduction = 0;
};

struct ChainOut {
  Mat K, L;
  StepTimes steps;
  double k_residual = 0, l_residual = 0;  ///< relative Riccati residuals (numerics/design/riccati.hpp)
  double checksum = 0;
};

Mat dc_gain(const StateSpace& s) { return s.D - s.C * s.A.partialPivLu().solve(s.B); }

double ms_since(std::chrono::steady_clock::time_point& t) {
  const auto now = std::chrono::steady_clock::now();
  const double ms = std::chrono::duration<double, std::milli>(now - t).count();
  t = now;
  return ms;
}

ChainOut chain(const StateSpace& g, const Eigen::VectorXd& w) {
  namespace d = amb::design;
  const Eigen::Index n = g.A.rows();
  ChainOut out;
  auto t = std::chrono::steady_clock::now();
  const auto lq = d::lqr(g.A, g.B, g.C.transpose() * g.C, 0.1 * Mat::Identity(2, 2));
  out.steps.lqr = ms_since(t);
  const auto kf = d::kalman(g.A, Mat::Identity(n, n), g.C, 150.0 * Mat::Identity(n, n), 0.05 * Mat::Identity(2, 2));
  out.steps.kalman = ms_since(t);
  out.K = lq.K;
  out.L = kf.L;
  out.k_residual = lq.residual_rel;
  out.l_residual = kf.residual_rel;
  const StateSpace kc{g.A - g.B * out.K - out.L * g.C, out.L, -out.K, Mat::Zero(2, 2), {}, {}};
  const auto hg = d::frequency_response(g, w);
  const auto hk = d::frequency_response(kc, w);
  out.steps.lqg_freqresp = ms_since(t);
  const auto gg = d::gramians(g);
  const auto gk = d::gramians(kc);
  const auto hsv_g = d::hankel_singular_values(g);
  const auto hsv_k = d::hankel_singular_values(kc);
  out.steps.gramians_hsv = ms_since(t);
  const auto bt = d::reduce(kc, 6, d::ReductionMethod::kTruncation);
  const auto spa = d::reduce(kc, 6, d::ReductionMethod::kSingularPerturbation);
  out.checksum = std::abs(hg.back()(0, 0)) + std::abs(hk.back()(0, 0)) + hsv_g(0) + hsv_k(0) + bt.hinf_error +
                 spa.hinf_error + dc_gain(kc).norm() + dc_gain(bt.sys).norm() + dc_gain(spa.sys).norm() +
                 gg.Wc(0, 0) + gk.Wo(0, 0);
  out.steps.reduction = ms_since(t);
  return out;
}

double rel_err(const Mat& x, const Mat& ref) { return (x - ref).norm() / ref.norm(); }

void register_plants() {
  const char* dir = std::getenv("AMB_OCTAVE_DIR");
  if (dir == nullptr) return;
  for (const int n : {20, 40, 100, 200, 400}) {
    const std::filesystem::path pp = std::filesystem::path(dir) / ("plant_" + std::to_string(n) + ".json");
    const std::filesystem::path po = std::filesystem::path(dir) / ("octave_" + std::to_string(n) + ".json");
    if (!std::filesystem::exists(pp) || !std::filesystem::exists(po)) continue;
    const json jp = read(pp), jo = read(po);
    const StateSpace g{matrix(jp.at("A")), matrix(jp.at("B")), matrix(jp.at("C")), matrix(jp.at("D")), {}, {}};
    const Mat k_oct = matrix(jo.at("K")), l_oct = matrix(jo.at("L"));
    const Mat k_schur = matrix(jo.at("K_schur")), l_schur = matrix(jo.at("L_schur"));
    const double octave_ms = 1e3 * jo.at("total_median_s").get<double>();
    benchmark::RegisterBenchmark(("BM_OctaveChain/" + std::to_string(n)).c_str(),
                                 [g, k_oct, l_oct, k_schur, l_schur, octave_ms](benchmark::State& state) {
                                   // Octave's grid: 2 pi logspace(0, 3, 50) rad/s.
                                   Eigen::VectorXd w(50);
                                   for (int k = 0; k < 50; ++k) w(k) = 2 * amb::kPi * std::pow(10.0, 3.0 * k / 49.0);
                                   ChainOut out;
                                   for (auto _ : state) {
                                     out = chain(g, w);
                                     benchmark::DoNotOptimize(out.checksum);
                                   }
                                   state.counters["K_rel_err"] = rel_err(out.K, k_oct);
                                   state.counters["L_rel_err"] = rel_err(out.L, l_oct);
                                   state.counters["K_schur_rel_err"] = rel_err(out.K, k_schur);
                                   state.counters["L_schur_rel_err"] = rel_err(out.L, l_schur);
                                   state.counters["K_residual"] = out.k_residual;
                                   state.counters["L_residual"] = out.l_residual;
                                   state.counters["octave_median_ms"] = octave_ms;
                                   state.counters["lqr_ms"] = out.steps.lqr;
                                   state.counters["kalman_ms"] = out.steps.kalman;
                                   state.counters["lqg_freqresp_ms"] = out.steps.lqg_freqresp;
                                   state.counters["gramians_hsv_ms"] = out.steps.gramians_hsv;
                                   state.counters["reduction_ms"] = out.steps.reduction;
                                 })
        ->Unit(benchmark::kMillisecond);
  }
}

const int registered = (register_plants(), 0);

}  // namespace
