// The paper end to end (schema paper_request; `amb paper`, run kind "paper"):
// the model, the PID, an FRF campaign on the simulated rig (whose truth
// differs from the model), validation, LQG1 and LQG2 from the validated
// model, step tests, three run-ups and Table 3 with ratios to PID -- section
// by section as Jeon, Ahn and Han do it. docs/PAPER_RIG.md says which values
// are the paper's and which are ours.
#include <chrono>
#include <cmath>
#include <sstream>

#include "app/codec/campaign_commands.hpp"
#include "app/codec/design_commands.hpp"
#include "app/codec/model_commands.hpp"
#include "app/codec/model_json.hpp"
#include "app/codec/runup_job.hpp"
#include "app/codec/schema.hpp"
#include "rt/core/error.hpp"

namespace amb::codec {

using nlohmann::json;

namespace {

std::vector<double> bending_hz(const model::RotorDescription& rotor, size_t n) {
  const json m = run_model_command("modes", {{"rotor", to_json(rotor)}, {"count", static_cast<int>(n + 1)}});
  std::vector<double> f = m.at("bending_hz").get<std::vector<double>>();
  if (f.size() > n) f.resize(n);
  return f;
}

json with_overrides(json base, const json& over) {
  for (auto it = over.begin(); it != over.end(); ++it) base[it.key()] = it.value();
  return base;
}

/// Table 3 of the three run-ups, each row with its ratios to PID's.
json paper_table3(const json& runups) {
  json t3 = json::array();
  const json& pid_rows = runups.at("PID").at("table3").at("rows");
  for (const char* k : {"PID", "LQG1", "LQG2"}) {
    const json& rows = runups.at(k).at("table3").at("rows");
    for (size_t p = 0; p < rows.size(); ++p) {
      json row = rows[p];
      row["controller"] = k;
      for (const char* f : {"low_um", "first_um", "second_um"}) {
        const json& a = rows[p][f];
        const json& b = pid_rows[p][f];
        row[std::string(f).substr(0, std::string(f).size() - 3) + "_ratio"] =
            a.is_number() && b.is_number() && b.get<double>() > 0 ? json(a.get<double>() / b.get<double>()) : json(nullptr);
      }
      t3.push_back(row);
    }
  }
  return t3;
}

/// The paper's pattern, evaluated on Table 3 (not enforced).
json paper_pattern(const json& t3) {
  auto ratio = [&](const char* k, size_t plane, const char* f) {
    for (const auto& r : t3)
      if (r["controller"] == k && r["plane"] == campaign::kPlaneNames[plane] && r[f].is_number()) return r[f].get<double>();
    return std::nan("");
  };
  // Each criterion: the ratios it looks at, and met = all below (above) the
  // bound, or null when a ratio does not exist (PID shows no such resonance).
  auto criterion = [&](const std::vector<std::pair<const char*, size_t>>& which, const char* field, double bound,
                       bool below) {
    json values = json::array();
    bool met = true, defined = true;
    for (const auto& [k, p] : which) {
      const double v = ratio(k, p, field);
      values.push_back({{"controller", k}, {"plane", campaign::kPlaneNames[p]}, {"ratio", std::isnan(v) ? json() : json(v)}});
      if (std::isnan(v)) defined = false;
      else met = met && (below ? v < bound : v >= bound);
    }
    return json{{"met", defined ? json(met) : json()}, {"bound", bound}, {"values", values}};
  };
  return {
      {"lqg1_first_below_10pct_all_planes", criterion({{"LQG1", 0}, {"LQG1", 1}, {"LQG1", 2}}, "first_ratio", 0.1, true)},
      {"lqg2_first_below_20pct_amb_planes", criterion({{"LQG2", 0}, {"LQG2", 2}}, "first_ratio", 0.2, true)},
      {"lqg2_second_below_50pct_amb_planes", criterion({{"LQG2", 0}, {"LQG2", 2}}, "second_ratio", 0.5, true)},
      {"low_speed_response_grows",
       criterion({{"LQG1", 0}, {"LQG1", 1}, {"LQG1", 2}, {"LQG2", 0}, {"LQG2", 1}, {"LQG2", 2}}, "low_ratio", 1.0, false)}};
}

}  // namespace

json run_paper(const json& req, const RunContext& ctx) {
  validate_schema("paper_request", req);
  const auto t0 = std::chrono::steady_clock::now();
  json model_req = json::object();
  if (req.contains("rotor")) model_req["rotor"] = req.at("rotor");
  else model_req["preset"] = req.value("preset", std::string("paper-rig"));
  const auto rotor = request_rotor(model_req);
  // The rig's truth: the paper rig's deviations unless given.
  const json rig = with_overrides(paper_rig_truth_json(req.value("seed", 1)), req.value("rig", json::object()));
  const int threads = req.value("threads", 0);
  // Stage weights for progress: FRF 60, validation 10, designs 5, steps 5, run-ups 20.
  double base = 0;
  auto stage = [&](double weight) {
    RunContext c = ctx;
    c.progress = [&ctx, &base, weight](double done, double total) {
      ctx.report(base + weight * (total > 0 ? done / total : 1.0), 100);
    };
    return c;
  };
  auto finish_stage = [&](double weight) {
    base += weight;
    ctx.report(base, 100);
  };
  json out;
  out["model"] = {{"rotor", to_json(rotor)}, {"bending_hz", bending_hz(rotor, 4)}};
  json pid_req = {{"rotor", to_json(rotor)}};
  if (req.contains("pid")) pid_req["pid"] = req.at("pid");
  const json pid = run_design_command("design-pid", pid_req);
  out["pid"] = {{"checks", pid.at("checks")}};
  ctx.check_abort();

  // 1. FRF campaign on the rig (the PID levitating).
  json frf_req = with_overrides({{"rotor", to_json(rotor)}, {"controller", pid}, {"rig", rig}, {"threads", threads},
                                 {"seed", req.value("seed", 1)}},
                                req.value("frf", json::object()));
  const json frf = run_frf(frf_req, stage(60));
  finish_stage(60);
  // 2. Validation from the nominal model.
  RunContext vctx = stage(10);
  const json val = run_validation({{"rotor", to_json(rotor)}, {"measured", frf}}, vctx);
  finish_stage(10);
  out["frf"] = {{"points", frf.at("frequencies_hz").size()}, {"ticks", frf.at("ticks")}, {"rig_time_s", frf.at("rig_time_s")},
                {"elapsed_s", frf.at("elapsed_s")}, {"threads", frf.at("threads")}};
  out["validation"] = {{"parameters", val.at("parameters")}, {"error_before", val.at("error_before")},
                       {"error_after", val.at("error_after")}, {"weighted_error_before", val.at("weighted_error_before")},
                       {"weighted_error_after", val.at("weighted_error_after")}, {"loop", val.at("loop")},
                       {"truth", rig}};
  // 3. LQG1 and LQG2 from the validated model.
  json controllers = {{"PID", pid}};
  // Table 2's weights give zone D on the validated model (delay 1.5 samples):
  // these settings (docs/PAPER_RIG.md, from a 90-design study) keep the
  // paper's structure -- modal weights, 6 states -- and stay in zone C.
  const json tuned = {{"LQG1", {{"q_rest", 0.7}, {"qe_scale", 50.0}}}, {"LQG2", {{"q_rest", 1.0}, {"qe_scale", 15.0}}}};
  for (const char* preset : {"LQG1", "LQG2"}) {
    ctx.check_abort();
    json lqg = with_overrides(with_overrides({{"preset", preset}}, tuned.at(preset)), req.value("lqg", json::object()));
    lqg = with_overrides(lqg, req.value(std::string(preset) == "LQG1" ? "lqg1" : "lqg2", json::object()));
    json dreq = {{"rotor", val.at("rotor")},
                 {"loop", {{"computation_delay_samples", val.at("loop").at("computation_delay_samples")}}},
                 {"lqg", lqg}};
    if (req.contains("pid")) dreq["pid"] = req.at("pid");  // the plant the LQG adds to is stabilised by this PID
    controllers[preset] = run_design_command("design-lqg", dreq);
  }
  finish_stage(5);
  out["designs"] = json::object();
  for (const char* k : {"LQG1", "LQG2"})
    out["designs"][k] = {{"checks", controllers[k].at("checks")}, {"lqg", controllers[k].at("design").value("weights", json())},
                         {"verdict", controllers[k].at("design").value("verdict", json())}};
  // 4. Step tests and 5. run-ups on the rig, per controller.
  out["step_tests"] = json::object();
  out["runups"] = json::object();
  for (const char* k : {"PID", "LQG1", "LQG2"}) {
    ctx.check_abort();
    const json sreq = with_overrides({{"rotor", to_json(rotor)}, {"controller", controllers[k]}, {"rig", rig}},
                                     req.value("step", json::object()));
    out["step_tests"][k] = run_step_test(sreq, RunContext{});
  }
  finish_stage(5);
  std::vector<double> pid_resonances;
  for (const char* k : {"PID", "LQG1", "LQG2"}) {
    const json rreq = with_overrides({{"rotor", to_json(rotor)}, {"controller", controllers[k]}, {"rig", rig}},
                                     req.value("runup", json::object()));
    const RunupJob job =
        runup_job_from_json(rreq, simulated_rig(rotor, rig, controller_from_json(controllers[k], "/controller")));
    RunContext rctx = stage(20.0 / 3);
    // Table 3 compares the controllers at the same modes: the LQG runs are
    // read around PID's resonance speeds (their own peaks are in "peaks").
    json r = run_runup_job(job, rctx, std::string(k) == "PID" ? nullptr : &pid_resonances);
    if (std::string(k) == "PID") pid_resonances = r.at("resonances_rpm").get<std::vector<double>>();
    finish_stage(20.0 / 3);
    r.erase("speeds_rpm");  // keep the summary small; the curves are in each run-up's own result
    r.erase("planes");
    r.erase("orbits");
    out["runups"][k] = r;
  }
  // 6. Table 3 with ratios to PID, and the paper's pattern evaluated on it.
  out["table3"] = paper_table3(out["runups"]);
  out["paper_pattern"] = paper_pattern(out["table3"]);
  out["controllers"] = controllers;
  out["elapsed_s"] = seconds_since(t0);
  ctx.report(100, 100);
  return out;
}

std::string table3_csv(const json& r) {
  std::ostringstream s;
  s << "controller,plane,low_um,first_um,first_rpm,second_um,second_rpm,low_ratio,first_ratio,second_ratio\n";
  auto v = [](const json& x) { return x.is_number() ? std::to_string(x.get<double>()) : std::string(); };
  for (const auto& row : r.at("table3"))
    s << row.at("controller").get<std::string>() << ',' << row.at("plane").get<std::string>() << ',' << v(row["low_um"])
      << ',' << v(row["first_um"]) << ',' << v(row["first_rpm"]) << ',' << v(row["second_um"]) << ','
      << v(row["second_rpm"]) << ',' << v(row["low_ratio"]) << ',' << v(row["first_ratio"]) << ','
      << v(row["second_ratio"]) << '\n';
  return s.str();
}

}  // namespace amb::codec
