#include "app/codec/runs.hpp"

#include "app/codec/calibration_json.hpp"
#include "app/codec/campaign_commands.hpp"
#include "app/codec/campaign_config.hpp"
#include "app/codec/design_commands.hpp"
#include "app/codec/model_commands.hpp"
#include "app/codec/rig_command.hpp"
#include "app/codec/runup_job.hpp"
#include "app/codec/schema.hpp"
#include "app/codec/sweep.hpp"

namespace amb::codec {

using nlohmann::json;

namespace {

using JsonRun = std::function<json(const json& request, const RunContext& ctx)>;

/// A kind whose run function takes the JSON request: prepare validates it
/// against the schema and the cross-field check, then the run gets it.
RunKind json_kind(std::string name, std::string schema, bool needs_rig, std::string summary, JsonRun fn,
                  std::function<void(const json&)> check = {}) {
  RunKind k{std::move(name), schema, needs_rig, std::move(summary), {}, check};
  k.prepare = [schema, check, fn = std::move(fn)](const json& req) -> PreparedRun {
    validate_schema(schema, req);
    if (check) check(req);
    return [fn, req](const RunContext& ctx) { return fn(req, ctx); };
  };
  return k;
}

/// A one-shot command (design-*, check, modes, ...): progress 0 then 1.
RunKind command_kind(const std::string& name, const std::string& schema, const std::string& summary,
                     json (*command)(const std::string&, const json&), std::function<void(const json&)> check = {}) {
  return json_kind(
      name, schema, false, summary,
      [name, command](const json& req, const RunContext& ctx) {
        ctx.check_abort();
        ctx.report(0, 1);
        json out = command(name, req);
        ctx.report(1, 1);
        return out;
      },
      std::move(check));
}

RunKind design_kind(const std::string& name, const std::string& summary) {
  return command_kind(name, "design_request", summary, run_design_command);
}

RunKind model_kind(const std::string& name, const std::string& summary,
                   std::function<void(const json&)> check = {}) {
  return command_kind(name, "model_request", summary, run_model_command, std::move(check));
}

std::vector<RunKind> make_kinds() {
  std::vector<RunKind> k;
  k.push_back(design_kind("design-pid", "decentralised PID controller file with its checks"));
  k.push_back(design_kind("design-lqg", "PID + parallel LQG (modal weighting, balanced reduction) with its checks"));
  k.push_back(design_kind("check", "closed-loop poles, margins and ISO 14839-3 zone of a controller"));
  k.push_back(design_kind("campbell-cl", "Campbell diagram of the rotor in closed loop with its PID"));
  k.push_back(model_kind("modes", "natural frequencies and mode shapes"));
  k.push_back(model_kind("campbell", "Campbell diagram and critical speeds"));
  k.push_back(model_kind("unbalance", "steady-state unbalance response, API 684"));
  k.push_back(model_kind("update",
                         "calibration: rotor parameters fitted to natural frequencies, closed-loop critical speeds, "
                         "FRF entries and run-up amplitude ratios, with confidence intervals",
                         check_update_request));
  k.push_back(json_kind("rig", "rig_request", true, "run the 10 kHz loop on the simulated rig for a while",
                        [](const json& req, const RunContext& ctx) {
                          ctx.check_abort();
                          ctx.report(0, 1);
                          json out = run_rig(req, ctx.abort);
                          ctx.check_abort();
                          ctx.report(1, 1);
                          return out;
                        }));
  k.push_back(json_kind("frf", "frf_request", true, "FRF campaign by stepped sine (or multisine) in closed loop, G = Y U^+",
                        run_frf, check_frf_request));
  k.push_back(json_kind("validation", "validation_request", false,
                        "fit kx, ki, delay so the model FRF matches a measured one", run_validation,
                        check_validation_request));
  // The run-up is typed end to end: prepare decodes it into a RunupJob.
  k.push_back({"runup", "runup_request", true, "unbalance run-up with 1x tracking at three planes and Table 3",
               prepare_runup, check_runup_request});
  k.push_back(json_kind("step-test", "step_test_request", true, "20 N step disturbance at the plant input", run_step_test,
                        check_step_test_request));
  k.push_back(json_kind("paper", "paper_request", true,
                        "the paper end to end: FRF, validation, LQG1/LQG2, step tests, run-ups, Table 3", run_paper,
                        check_paper_request));
  // The sweep is typed end to end: prepare decodes it into a SweepSpec.
  k.push_back({"sweep", "sweep_request", false,
               "Monte Carlo robustness study or design grid: checks (and run-ups, step tests) per sample, summary",
               prepare_sweep, [](const json& req) { sweep_spec_from_json(req); }});
  return k;
}

}  // namespace

const std::vector<RunKind>& run_kinds() {
  static const std::vector<RunKind> kinds = make_kinds();
  return kinds;
}

const RunKind* find_run_kind(std::string_view name) {
  for (const auto& k : run_kinds())
    if (k.name == name) return &k;
  return nullptr;
}

}  // namespace amb::codec
