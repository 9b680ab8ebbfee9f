// RunManager, where a request enters: the one validation of a run request
// (start, resume), the references it names inlined into its params, and the
// provenance of what the run really got. See run_manager.hpp.
#include <unistd.h>

#include <algorithm>
#include <functional>
#include <map>

#include "daemon/api/limits.hpp"
#include "daemon/runs/run_manager.hpp"
#include "rt/core/error.hpp"
#include "app/codec/campaign_config.hpp"
#include "app/codec/frf_json.hpp"
#include "app/codec/schema.hpp"

namespace amb::daemon {

using nlohmann::json;

namespace {

bool schema_has_property(const std::string& schema, const std::string& property) {
  try {
    const json s = json::parse(codec::schema_text(schema));
    return s.contains("properties") && s.at("properties").contains(property);
  } catch (const std::exception&) {
    return false;
  }
}

std::string hostname() {
  char buf[256] = {};
  if (gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}

/// Runs `check` on the params, its pointers under /params.
void checked_params(const std::function<void()>& check) {
  try {
    check();
  } catch (const ConfigError& e) {
    throw ConfigError("/params" + e.field(), e.detail());
  }
}

/// The measured FRF from an unfinished frf run's committed rows (index
/// order, each index once), marked partial.
json partial_frf(std::vector<json> rows, std::int64_t run_id, const json& run) {
  std::map<std::int64_t, json> by_index;
  for (auto& r : rows) by_index.emplace(r.at("index").get<std::int64_t>(), std::move(r));
  json m = {{"frequencies_hz", json::array()}, {"G_re", json::array()}, {"G_im", json::array()},
            {"coherence", json::array()}, {"std_error", json::array()}};
  for (auto& [i, r] : by_index) {
    m["frequencies_hz"].push_back(r.at("frequency_hz"));
    for (const char* k : {"G_re", "G_im", "coherence", "std_error"}) m[k].push_back(r.at(k));
  }
  m["partial"] = {{"frf_run_id", run_id},
                  {"state", run.at("state")},
                  {"planned_points", run.at("progress").at("total")},
                  {"max_frequency_hz", m["frequencies_hz"].empty() ? json(nullptr) : m["frequencies_hz"].back()}};
  return m;
}

}  // namespace

QueueFull::QueueFull(int queued, int retry_after_s)
    : ApiError(429, "Run queue full",
               std::to_string(queued) + " runs are waiting for a worker, the most this daemon queues; retry in about " +
                   std::to_string(retry_after_s) + " s",
               "", {{"queued", queued}, {"retry_after_s", retry_after_s}}),
      retry_after_s_(retry_after_s) {}

json RunManager::start(const json& body) { return dispatch(prepare(body)); }

const KindInfo& RunManager::kind_or_422(const std::string& name) const {
  if (const KindInfo* k = find_kind(name)) return *k;
  std::string names;
  for (const auto& k : kinds_) names += (names.empty() ? "" : ", ") + k.name;
  throw ApiError(422, "Unknown run kind", "unknown kind '" + name + "'; known: " + names, "/kind");
}

RunManager::Prepared RunManager::prepare(const json& body) {
  codec::validate_schema("api_run_start", body);
  Prepared p;
  const std::string kind_name = body.at("kind").get<std::string>();
  p.kind = &kind_or_422(kind_name);
  const KindInfo& kind = *p.kind;
  p.params = body.value("params", json::object());
  // On hardware, the frf and runup campaigns run live on the loop (the same
  // campaign code that runs on a private simulated rig in simulation); the
  // other rig-time kinds only simulate, and are refused rather than run while
  // the operator believes the rig is being measured.
  if (kind.needs_rig && !kind.daemon_kind && rig_ != nullptr && rig_->backend() != "sim") {
    if (kind_name == "frf" || kind_name == "runup") {
      if (p.params.contains("live") && !p.params.at("live").get<bool>())
        throw ApiError(422, "Invalid input", "on the '" + rig_->backend() + "' backend campaigns run live", "/params/live");
      p.params["live"] = true;
    } else {
      throw ApiError(409, "Not on hardware",
                     "run kind '" + kind_name + "' runs on a simulated rig only; this daemon drives the '" +
                         rig_->backend() + "' backend (frf and runup run live; 'record' records the rig)",
                     "/kind");
    }
  }
  const bool live = p.params.value("live", false);
  json provenance = {{"software", {{"name", "ambd"}, {"version", options_.version}}},
                     {"kind", kind_name},
                     {"host", hostname()},
                     {"rig", rig_ ? json{{"backend", rig_->backend()}, {"rt", rig_->policy()}} : json(nullptr)}};
  p.row.kind = kind_name;
  p.row.request = body;
  inline_references(body, p, provenance);
  // As the CLI does: a kind that takes a rotor gets the paper rig when the
  // request names no rotor, preset or plant.
  if (!p.params.contains("rotor") && !p.params.contains("preset") && !p.params.contains("plant") &&
      schema_has_property(kind.schema, "preset"))
    p.params["preset"] = "paper-rig";
  // Rig-time runs play the daemon's simulated rig unless they bring their own.
  if (kind.needs_rig && !live && !p.params.contains("rig") && !options_.sim_rig.empty() &&
      schema_has_property(kind.schema, "rig"))
    p.params["rig"] = options_.sim_rig;
  codec::validate_schema(kind.schema, p.params, "/params");
  if (kind.check) checked_params([&] { kind.check(p.params); });
  if (kind.needs_rig) check_speed_limits(p.params, "/params", kRigSpeedLimitRpm);
  provenance["params_hash"] = hash_hex(p.params.dump());
  // What the run really got beyond its request: the rig it ran on.
  if (kind.needs_rig && provenance["rig"].is_object()) {
    provenance["rig"]["live"] = live;
    if (!live) provenance["rig"]["simulated"] = p.params.value("rig", json::object());
  }
  p.row.provenance = provenance;
  p.owns_rig = kind.needs_rig && (kind.daemon_kind || live);
  return p;
}

void RunManager::inline_references(const json& body, Prepared& p, json& provenance) {
  if (body.contains("controller_id")) {
    const auto id = body.at("controller_id").get<std::int64_t>();
    auto c = store_.controller(id);
    if (!c) throw ApiError(422, "Unknown controller", "no controller " + std::to_string(id), "/controller_id");
    p.params["controller"] = c->at("file");
    provenance["controller"] = {{"id", id}, {"hash", c->at("hash")}};
    p.row.controller_id = id;
  }
  if (body.contains("model_id")) {
    const auto id = body.at("model_id").get<std::int64_t>();
    auto m = store_.model(id);
    if (!m) throw ApiError(422, "Unknown model", "no model " + std::to_string(id), "/model_id");
    p.params.erase("preset");  // the model replaces any preset
    p.params["rotor"] = m->at("rotor");
    provenance["model"] = {{"id", id}, {"hash", m->at("hash")}};
    p.row.model_id = id;
  }
  if (body.contains("frf_run_id")) inline_measured_frf(body.at("frf_run_id").get<std::int64_t>(), p, provenance);
}

void RunManager::inline_measured_frf(std::int64_t id, Prepared& p, json& provenance) {
  auto r = store_.run(id);
  if (!r) throw ApiError(422, "Unknown run", "no run " + std::to_string(id), "/frf_run_id");
  const std::string state = r->at("state").get<std::string>();
  const bool unfinished_frf = r->at("kind") == "frf" && (state == "interrupted" || state == "aborted");
  if (unfinished_frf) {
    // An FRF that stopped early is still a measurement at the points it
    // committed: the low-frequency end of the grid, enough to fit on.
    auto rows = store_.all_points(id);
    const auto n = static_cast<int>(rows.size());
    if (n < options_.min_partial_frf_points)
      throw ApiError(409, "Too few FRF points",
                     "run " + std::to_string(id) + " is " + state + " with " + std::to_string(n) +
                         " committed points; a validation on a partial FRF needs at least " +
                         std::to_string(options_.min_partial_frf_points),
                     "/frf_run_id",
                     {{"state", state}, {"points", n}, {"min_points", options_.min_partial_frf_points}});
    p.params["measured"] = partial_frf(std::move(rows), id, *r);
    provenance["frf_run"] = {{"id", id}, {"kind", r->at("kind")}, {"state", state}, {"points", n},
                             {"points_hash", hash_hex(p.params["measured"].dump())}};
  } else {
    auto text = store_.run_result(id);
    if (state != "completed" || !text)
      throw ApiError(409, "Run not completed",
                     "run " + std::to_string(id) + " is " + state +
                         "; its result is needed (or, for an interrupted or aborted frf run, its committed points)",
                     "/frf_run_id", {{"state", state}});
    p.params["measured"] = json::parse(*text);
    provenance["frf_run"] = {{"id", id}, {"kind", r->at("kind")}, {"result_hash", hash_hex(*text)}};
  }
  p.row.frf_run_id = id;
}

json RunManager::resume(std::int64_t id) {
  auto old = store_.run(id);
  if (!old) throw ApiError(404, "Not found", "no run " + std::to_string(id));
  const std::string state = old->at("state").get<std::string>();
  if (old->at("kind") != "frf")
    throw ApiError(409, "Not resumable", "only frf campaigns resume; run " + std::to_string(id) + " is a " +
                                             old->at("kind").get<std::string>() + " run", "", {{"kind", old->at("kind")}});
  if (state != "interrupted" && state != "aborted" && state != "failed")
    throw ApiError(409, "Not resumable",
                   "run " + std::to_string(id) + " is " + state + "; only an interrupted, aborted or failed run resumes",
                   "", {{"state", state}});
  refuse_if_resumed(id);
  Prepared p = prepare(store_.run_request(id).value_or(json::object()));
  const json was = old->at("provenance").value("params_hash", json()), now = p.row.provenance.at("params_hash");
  if (was != now)
    throw ApiError(409, "Campaign changed",
                   "run " + std::to_string(id) + " was started with parameters this daemon would not give it now (its "
                   "simulated rig, controller or model differ): its points belong to another campaign",
                   "", {{"params_hash", was}, {"params_hash_now", now}});
  auto rows = store_.all_points(id);
  const auto kept = rows.size();
  p.params["resume"] = {{"points", std::move(rows)}};
  codec::validate_schema(p.kind->schema, p.params, "/params");
  checked_params([&] { (void)codec::resumed_frf_rows(p.params, codec::frf_config(p.params)); });
  p.row.resumed_from_run_id = id;
  p.row.provenance["resumed_from"] = {{"run_id", id}, {"state", state}, {"points_kept", kept}};
  return dispatch(std::move(p));
}

}  // namespace amb::daemon
