#include "daemon/api/rig_routes.hpp"

#include <functional>
#include <memory>
#include <mutex>
#include <optional>

#include "app/codec/schema.hpp"
#include "daemon/api/request_params.hpp"
#include "daemon/api/router.hpp"

namespace amb::daemon {

using nlohmann::json;
using PathParams = RouteParams;

namespace {

ActivationService& activation_or_503(Services& s) {
  if (s.activation == nullptr) throw ApiError(503, "Unavailable", "this daemon has no activation service");
  return *s.activation;
}

// The answer to an activation once its job finished: 200 with the rig state
// when the loop took the controller, 409 with the reason and the checks
// (poles, per-channel margins and zones) when it did not.
Response activation_response(const json& job, LiveRig& rig) {
  const std::string state = job.at("state").get<std::string>();
  const json& checks = job.at("checks");
  if (state == "active") {
    json st = rig.state();
    st["activation_check"] = checks;
    st["activation_id"] = job.at("id");
    return json_response(200, st);
  }
  if (state == "failed")
    return problem_response(422, "Check failed", job.at("error").value("detail", std::string("the check failed")), "",
                            {{"reason", "check_failed"}, {"activation_id", job.at("id")}});
  if (state == "not_taken")
    return problem_response(409, "Controller not taken", job.at("error").value("detail", std::string()), "",
                            {{"reason", "loop_not_accepting"}, {"activation_id", job.at("id")}});
  json poles = json::array();
  double unstable_at = -1;
  for (const auto& sp : checks.at("speeds")) {
    if (sp.at("stable").get<bool>()) continue;
    poles = sp.at("unstable_poles");
    unstable_at = sp.at("speed_rpm").get<double>();
    break;
  }
  json c = {{"stable", checks.at("stable")},
            {"max_pole_modulus", checks.at("max_pole_modulus")},
            {"poles", poles},
            {"unstable_at_rpm", unstable_at >= 0 ? json(unstable_at) : json(nullptr)},
            {"iso14839_zone", checks.at("iso14839_zone")},
            {"zones", checks.at("channels")},
            {"min_delay_margin_s", checks.at("min_delay_margin_s")},
            {"required_delay_margin_s", checks.at("required_delay_margin_s")},
            {"profile", checks.at("profile")},
            {"speeds", checks.at("speeds")}};
  const bool needs_override = state == "needs_override";
  return problem_response(409, needs_override ? "Override required" : "Controller refused",
                          checks.at("detail").get<std::string>(), "",
                          {{"reason", checks.at("reason")},
                           {"decision", checks.at("decision")},
                           {"overridable", checks.value("overridable", needs_override)},
                           {"checks", c},
                           {"activation_id", job.at("id")}});
}

}  // namespace

Response rig_state(const Request&, Services& s, const PathParams&) { return json_response(200, s.rig.state()); }

Response rig_command(const Request& req, Services& s, const PathParams&) {
  const json body = parse_body(req);
  codec::validate_schema("api_rig_command", body);
  const std::string c = body.at("command").get<std::string>();
  // Stopping the rotor is never refused: not while a run owns the rig (the
  // run is aborted), not under any load.
  if (c == "stop" || c == "emergency_stop") {
    if (auto id = s.runs.rig_run()) {
      try {
        s.runs.abort(*id);
      } catch (const ApiError&) {
        // it finished meanwhile
      }
    }
    if (c == "stop") s.rig.stop_rotor();
    else s.rig.emergency_stop();
    return json_response(200, s.rig.state());
  }
  refuse_if_rig_owned(s);
  if (c == "levitate") s.rig.levitate();
  else if (c == "speed") s.rig.set_speed_rpm(body.at("speed_rpm").get<double>());
  else s.rig.clear_fault();
  // The loop takes the command at its next tick (100 us); the state answered
  // is the daemon's view (speed_command_rpm, levitate_command) at once.
  return json_response(200, s.rig.state());
}

Response rig_profile(const Request&, Services& s, const PathParams&) {
  return json_response(200, activation_or_503(s).profile_json());
}

Response set_rig_profile(const Request& req, Services& s, const PathParams&) {
  const json body = parse_body(req);
  codec::validate_schema("api_rig_profile", body);
  ActivationService& a = activation_or_503(s);
  if (body.contains("reset")) {
    a.reset_profile();
  } else if (body.contains("profile")) {
    app::RigProfile p = app::profile_from_json(body.at("profile"), "/profile");
    p.io = s.rig.backend();
    a.set_profile(std::move(p));
  } else {
    const std::int64_t id = body.at("validation_run_id").get<std::int64_t>();
    const json run = get_run_or_404(s, id);
    if (run.at("kind") != "validation" || run.at("state") != "completed")
      throw ApiError(409, "Not a completed validation", "run " + std::to_string(id) + " is a " +
                                                            run.at("kind").get<std::string>() + " run, " +
                                                            run.at("state").get<std::string>(),
                     "/validation_run_id");
    const auto text = s.store.run_result(id);
    if (!text) throw ApiError(409, "No result", "run " + std::to_string(id) + " has no result", "/validation_run_id");
    a.set_profile(app::validated_profile(a.profile(), json::parse(*text), id));
  }
  return json_response(200, a.profile_json());
}

Response list_events(const Request& req, Services& s, const PathParams&) {
  std::string severity;
  if (auto it = req.query.find("severity"); it != req.query.end()) severity = it->second;
  if (!severity.empty() && severity != "info" && severity != "warning" && severity != "alarm")
    throw ApiError(400, "Bad query parameter", "severity is info, warning or alarm", "", {{"parameter", "severity"}});
  if (severity == "info") severity.clear();
  return json_response(200, page_json(s.store.rig_events(cursor_query(req), limit_query(req), severity)));
}

Response get_activation(const Request&, Services& s, const PathParams& p) {
  const std::int64_t id = id_param(p);
  auto j = activation_or_503(s).job(id);
  if (!j) throw ApiError(404, "Not found", "no activation " + std::to_string(id));
  return json_response(200, *j);
}

// Checks run on the activation service's thread against the running rig
// profile (daemon/rig/activation_service.hpp). The handler returns at once
// with a deferred response, completed when the job finishes: clients see
// 200 / 409 as before, and no handler thread waits meanwhile.
Response activate_controller(const Request& req, Services& s, const PathParams& p) {
  const std::int64_t id = id_param(p);
  json body = json::object();
  if (!req.body.empty()) body = parse_body(req);
  codec::validate_schema("api_activate", body);
  const json c = get_controller_or_404(s, id);
  refuse_if_rig_owned(s);
  std::optional<std::string> reason;
  if (body.contains("override")) reason = body.at("override").at("reason").get<std::string>();
  struct Pending {
    std::mutex m;
    std::optional<Response> ready;
    std::function<void(Response)> complete;
  };
  auto pending = std::make_shared<Pending>();
  LiveRig& rig = s.rig;
  activation_or_503(s).submit(id, c.at("name").get<std::string>(), c.at("file"), reason,
                              [pending, &rig](const json& job) {
                                Response out = activation_response(job, rig);
                                std::function<void(Response)> complete;
                                {
                                  std::lock_guard lock(pending->m);
                                  if (!pending->complete) {
                                    pending->ready = std::move(out);
                                    return;
                                  }
                                  complete = pending->complete;
                                }
                                complete(std::move(out));
                              });
  Response r;
  r.defer = [pending](std::function<void(Response)> complete) {
    std::optional<Response> ready;
    {
      std::lock_guard lock(pending->m);
      if (pending->ready) ready = std::move(pending->ready);
      else pending->complete = complete;
    }
    if (ready) complete(std::move(*ready));
  };
  return r;
}

}  // namespace amb::daemon
