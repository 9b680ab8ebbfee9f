// The sweep spec, its samples and executors (app/codec/sweep.hpp).
#include "app/codec/sweep.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>

#include "app/codec/design_commands.hpp"
#include "app/codec/runs.hpp"
#include "rt/core/error.hpp"

using namespace amb::codec;
using nlohmann::json;

namespace {

json lqg2_controller() {
  static const json c = [] {
    json f = run_design_command("design-lqg", {{"preset", "paper-rig"}, {"lqg", {{"preset", "LQG2"}}}});
    f.erase("design");
    f.erase("checks");
    return f;
  }();
  return c;
}

json relative_normal(const std::string& name, const json& pointers, double std) {
  return {{"name", name}, {"pointers", pointers}, {"relative", true},
          {"distribution", {{"type", "normal"}, {"mean", 1.0}, {"std", std}}}};
}

json robustness_request(int samples) {
  return {{"base", {{"request", {{"preset", "paper-rig"}, {"controller", lqg2_controller()}}}}},
          {"parameters",
           {relative_normal("kx", {"/request/rotor/ambs/0/kx_n_m", "/request/rotor/ambs/1/kx_n_m"}, 0.05),
            relative_normal("ki", {"/request/rotor/ambs/0/ki_n_a", "/request/rotor/ambs/1/ki_n_a"}, 0.05),
            relative_normal("amplifier_bandwidth", {"/request/loop/amplifier_bandwidth_hz"}, 0.05)}},
          {"sampling", {{"method", "monte-carlo"}, {"samples", samples}}},
          {"seed", 5},
          {"threads", 2}};
}

std::string field_of_error(const json& req) {
  try {
    sweep_spec_from_json(req);
  } catch (const amb::ConfigError& e) {
    return e.field() + " | " + e.detail();
  }
  return "(accepted)";
}

std::string temp_path(const std::string& name) {
  const std::string p = std::string(AMB_BINARY_DIR) + "/sweep_test_" + name;
  std::remove(p.c_str());
  return p;
}

}  // namespace

TEST(Sweep, TheExplicitBaseChecksTheSameLoopAsTheControllerFileItself) {
  // A one-point grid at scale 1: the preset made explicit (AMB gains from the
  // magnets, loop defaults) must check exactly as `amb check` does.
  json req = robustness_request(1);
  req["parameters"] = {{{"pointer", "/request/rotor/ambs/0/kx_n_m"}, {"relative", true}, {"values", {1.0}}}};
  req["sampling"] = {{"method", "full-grid"}};
  const auto spec = sweep_spec_from_json(req);
  const json row = evaluate_sample(spec, 0);
  const json direct = run_design_command("check", {{"preset", "paper-rig"}, {"controller", lqg2_controller()}});
  EXPECT_EQ(row.at("figures").at("max_pole_modulus").get<double>(), direct.at("max_pole_modulus").get<double>());
  double peak = 0;
  for (const auto& s : direct.at("sensitivity")) peak = std::max(peak, s.at("peak").get<double>());
  EXPECT_EQ(row.at("figures").at("sensitivity_peak").get<double>(), peak);
  EXPECT_EQ(row.at("zone"), direct.at("iso14839_zone"));
}

TEST(Sweep, BadInputIsRefusedWithAPointer) {
  json req = robustness_request(10);
  req["parameters"][0]["pointers"][1] = "/request/rotor/ambs/7/kx_n_m";
  EXPECT_EQ(field_of_error(req).rfind("/parameters/0/pointers/1 | '/request/rotor/ambs/7/kx_n_m' names nothing", 0), 0u)
      << field_of_error(req);
  req = robustness_request(10);
  req["parameters"][2]["distribution"]["std"] = -0.1;
  EXPECT_EQ(field_of_error(req).rfind("/parameters/2/distribution/std", 0), 0u) << field_of_error(req);
  req = robustness_request(1000001);
  EXPECT_EQ(field_of_error(req).rfind("/sampling/samples", 0), 0u) << field_of_error(req);
  req = robustness_request(10);
  req["sampling"] = {{"method", "full-grid"}};
  req["parameters"] = {{{"pointer", "/request/rotor/ambs/0/name"}, {"values", {1, 2}}}};
  EXPECT_EQ(field_of_error(req), "/parameters/0/pointer | '/request/rotor/ambs/0/name' names a string, not a number");
  // 101^3 grid points > 1e6.
  json big = {{"pointer", "/request/loop/amplifier_bandwidth_hz"}, {"range", {{"from", 1000}, {"to", 2000}, {"count", 101}}}};
  req["parameters"] = {big, big, big};
  EXPECT_EQ(field_of_error(req).rfind("/parameters | the full grid has 1030301 points", 0), 0u) << field_of_error(req);
}

TEST(Sweep, LatinHypercubeSamplesFillEveryStratumOfEveryParameter) {
  json req = robustness_request(40);
  req["sampling"] = {{"method", "latin-hypercube"}, {"samples", 40}};
  req["parameters"] = {{{"pointer", "/request/lqg/q_rest"}, {"range", {{"from", 0.1}, {"to", 0.5}}}},
                       {{"pointer", "/request/lqg/reduced_order"}, {"range", {{"from", 4}, {"to", 8}}}}};
  req["base"]["request"] = {{"preset", "paper-rig"}, {"lqg", {{"preset", "LQG2"}}}};
  const auto spec = sweep_spec_from_json(req);
  EXPECT_EQ(spec.evaluate, "design-lqg");
  std::set<int> strata;
  std::set<double> orders;
  for (std::size_t i = 0; i < 40; ++i) {
    const auto v = sample_values(spec, i);
    strata.insert(static_cast<int>(std::floor((v[0] - 0.1) / 0.4 * 40)));
    orders.insert(v[1]);
  }
  EXPECT_EQ(strata.size(), 40u);
  EXPECT_EQ(*strata.begin(), 0);
  EXPECT_EQ(*strata.rbegin(), 39);
  EXPECT_EQ(orders, (std::set<double>{4, 5, 6, 7, 8}));  // an integer stays an integer
  const json doc = sample_document(spec, sample_values(spec, 3));
  EXPECT_TRUE(doc.at("request").at("lqg").at("reduced_order").is_number_integer());
}

TEST(Sweep, ShardsWriteTheLocalExecutorsRowsBitwiseAndAResumedShardAddsNone) {
  const json req = robustness_request(12);
  std::vector<std::string> local;
  RunContext ctx;
  ctx.point = [&](const json& row) { local.push_back(row.dump()); };
  const json result = run_sweep(sweep_spec_from_json(req), ctx);
  ASSERT_EQ(local.size(), 12u);
  EXPECT_EQ(result.at("summary").at("rows"), 12);
  std::vector<std::string> sharded;
  for (int k = 0; k < 2; ++k) {
    json sreq = req;
    sreq["threads"] = 1;
    sreq["shard"] = {{"first", 6 * k}, {"count", 6}, {"results_file", temp_path("rows_" + std::to_string(k))}};
    const auto spec = sweep_spec_from_json(sreq);
    if (k == 1) {  // a killed task: three rows and a torn fourth
      run_sweep([&] { json s = sreq; s["shard"]["count"] = 3; return sweep_spec_from_json(s); }(), {});
      std::ofstream(spec.shard->results_file, std::ios::app) << "{\"sample_index\": 9, \"figu";
    }
    const json r = run_sweep(spec, {});
    EXPECT_EQ(r.at("rows_written"), k == 1 ? 3 : 6);
    EXPECT_EQ(run_sweep(spec, {}).at("rows_written"), 0);
    for (const auto& row : read_sweep_rows(spec.shard->results_file)) sharded.push_back(row.dump());
  }
  EXPECT_EQ(sharded, local);
}

TEST(Sweep, SummaryCountsZonesOnceAndFindsTheWorstCase) {
  const auto spec = sweep_spec_from_json(robustness_request(8));
  std::vector<json> rows;
  for (std::size_t i = 0; i < 8; ++i) rows.push_back(evaluate_sample(spec, i));
  rows.push_back(rows[3]);  // imported twice
  const json s = summarize_sweep(spec, rows);
  EXPECT_EQ(s.at("rows"), 8);
  double total = 0, worst = 0;
  for (const auto& [k, v] : s.at("zone_probability").items()) total += v.get<double>();
  for (const auto& r : rows) worst = std::max(worst, r.at("figures").at("sensitivity_peak").get<double>());
  EXPECT_NEAR(total, 1.0, 1e-15);
  EXPECT_EQ(s.at("worst").at("sensitivity_peak").at("value").get<double>(), worst);
}

TEST(Sweep, IsARunKind) {
  const RunKind* k = find_run_kind("sweep");
  ASSERT_NE(k, nullptr);
  EXPECT_EQ(k->schema, "sweep_request");
  EXPECT_THROW(k->prepare(json{{"base", json::object()}}), amb::ConfigError);
}

TEST(Sweep, ARunUpPerSampleReadsTable3AsTheRunUpCommandDoes) {
  const json runup = {{"max_rpm", 6000}, {"accel_rpm_s", 1500}, {"unbalance_kg_m", 1e-5}};
  json req = robustness_request(1);
  req["base"]["runup"] = runup;
  req["parameters"] = {{{"pointer", "/runup/unbalance_kg_m"}, {"values", {1e-5}}}};
  req["sampling"] = {{"method", "full-grid"}};
  const json row = evaluate_sample(sweep_spec_from_json(req), 0);
  json direct_req = runup;
  direct_req["preset"] = "paper-rig";
  direct_req["controller"] = lqg2_controller();
  const json direct = find_run_kind("runup")->run(direct_req, {});
  for (const auto& t : direct.at("table3").at("rows")) {
    const std::string p = "runup_" + t.at("plane").get<std::string>();
    ASSERT_TRUE(row.at("figures").contains(p + "_first_um")) << row.dump();
    EXPECT_NEAR(row.at("figures").at(p + "_first_um").get<double>(), t.at("first_um").get<double>(),
                1e-9 * t.at("first_um").get<double>());
    EXPECT_NEAR(row.at("figures").at(p + "_low_um").get<double>(), t.at("low_um").get<double>(),
                1e-9 * t.at("low_um").get<double>());
  }
}

// Issue 17's sanity check: on the paper rig (PID + LQG2), does kx have the
// largest rank correlation with the sensitivity peak among kx, ki and the
// amplifier bandwidth? It does not (docs/PERFORMANCE.md, "Sweeps", has the
// numbers): the largest peak is on channel 1 at 428 Hz, where the loop gain
// is ki x controller x amplifier and the negative stiffness kx is small
// beside the modal stiffness, so ki and the amplifier's phase lag set it.
// kx, the negative stiffness, instead sets the slowest closed-loop pole (the
// rigid-body mode): the largest rank correlation with the max pole modulus.
// The test asserts both as measured; a change of model that moves them fails it.
TEST(SweepPhysics, PaperRigRankCorrelationsOfKxKiAndAmplifierBandwidth) {
  const auto spec = sweep_spec_from_json(robustness_request(200));
  const json s = run_sweep(spec, {}).at("summary").at("spearman");
  auto rho = [&](const char* p, const char* f) { return s.at(p).at(f).get<double>(); };
  std::printf("spearman with sensitivity_peak: kx %.3f ki %.3f amplifier_bandwidth %.3f\n",
              rho("kx", "sensitivity_peak"), rho("ki", "sensitivity_peak"), rho("amplifier_bandwidth", "sensitivity_peak"));
  std::printf("spearman with max_pole_modulus: kx %.3f ki %.3f amplifier_bandwidth %.3f\n",
              rho("kx", "max_pole_modulus"), rho("ki", "max_pole_modulus"), rho("amplifier_bandwidth", "max_pole_modulus"));
  // Sensitivity peak: the amplifier bandwidth first (more bandwidth, less lag, lower peak), kx last.
  EXPECT_LT(rho("amplifier_bandwidth", "sensitivity_peak"), -0.8);
  EXPECT_GT(std::abs(rho("ki", "sensitivity_peak")), std::abs(rho("kx", "sensitivity_peak")));
  EXPECT_LT(std::abs(rho("kx", "sensitivity_peak")), 0.2);
  // Max pole modulus: kx first (a stiffer negative spring, a slower rigid-body pole).
  EXPECT_LT(rho("kx", "max_pole_modulus"), -0.7);
  EXPECT_GT(std::abs(rho("kx", "max_pole_modulus")), std::abs(rho("ki", "max_pole_modulus")));
  EXPECT_GT(std::abs(rho("kx", "max_pole_modulus")), std::abs(rho("amplifier_bandwidth", "max_pole_modulus")));
}

TEST(Sweep, ADesignGridHasAParetoSetOfNonDominatedDesigns) {
  json req = robustness_request(1);
  req["base"]["request"] = {{"preset", "paper-rig"}, {"lqg", {{"preset", "LQG2"}}}};
  req["sampling"] = {{"method", "full-grid"}};
  req["parameters"] = {{{"pointer", "/request/lqg/q_rest"}, {"values", {0.05, 0.2, 0.8}}},
                       {{"pointer", "/request/lqg/qe_scale"}, {"values", {50, 150}}}};
  req["pareto"] = {"sensitivity_peak", "max_pole_modulus"};
  const json s = run_sweep(sweep_spec_from_json(req), {}).at("summary");
  const auto& set = s.at("pareto").at("set");
  ASSERT_FALSE(set.empty());
  // No member dominates another (checked here from the figures themselves).
  for (const auto& a : set)
    for (const auto& b : set) {
      const auto& fa = a.at("figures");
      const auto& fb = b.at("figures");
      const bool le = fa.at("sensitivity_peak") <= fb.at("sensitivity_peak") && fa.at("max_pole_modulus") <= fb.at("max_pole_modulus");
      const bool lt = fa.at("sensitivity_peak") < fb.at("sensitivity_peak") || fa.at("max_pole_modulus") < fb.at("max_pole_modulus");
      EXPECT_FALSE(le && lt) << a.dump() << " dominates " << b.dump();
    }
}

TEST(Sweep, ImportedResultsFilesGiveTheLocalSummaryWithEachSampleOnce) {
  json req = robustness_request(8);
  const json local = run_sweep(sweep_spec_from_json(req), {}).at("summary");
  std::vector<std::string> files;
  for (int k = 0; k < 3; ++k) {  // Kubernetes-style index shards of 3
    json sreq = req;
    sreq["shard"] = {{"index", k}, {"of", 3}, {"results_file", temp_path("k8s_" + std::to_string(k))}};
    const auto spec = sweep_spec_from_json(sreq);
    EXPECT_EQ(spec.shard->count, k < 2 ? 3u : 2u);
    run_sweep(spec, {});
    files.push_back(spec.shard->results_file);
  }
  files.push_back(files.front());  // one file twice: its rows count once
  req["import_rows"] = files;
  int emitted = 0;
  RunContext ctx;
  ctx.point = [&](const json&) { ++emitted; };
  EXPECT_EQ(run_sweep(sweep_spec_from_json(req), ctx).at("summary"), local);
  EXPECT_EQ(emitted, 8);
}
