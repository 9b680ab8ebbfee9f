#include "daemon/storage/store.hpp"

// GCC 12 reports -Wmaybe-uninitialized inside std::variant's copy for
// initializer lists of SqlValue that mix alternatives (a known false positive
// of its inliner, e.g. GCC bug 107138); which function it fires on depends on
// inlining decisions elsewhere in this file.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif

#include <sodium.h>

#include <cstring>
#include <functional>

namespace amb::daemon {

using nlohmann::json;

std::string hash_hex(const std::string& data) {
  static const int sodium_ready = sodium_init();  // idempotent; < 0 only when no entropy source
  if (sodium_ready < 0) throw StorageError("libsodium failed to initialise");
  unsigned char h[crypto_generichash_BYTES];
  crypto_generichash(h, sizeof h, reinterpret_cast<const unsigned char*>(data.data()), data.size(), nullptr, 0);
  char hex[2 * crypto_generichash_BYTES + 1];
  sodium_bin2hex(hex, sizeof hex, h, sizeof h);
  return hex;
}

namespace {

SqlValue opt(const std::optional<std::int64_t>& v) {
  if (v) return *v;
  return nullptr;
}

json parse_col(const json& v) { return v.is_string() ? json::parse(v.get<std::string>()) : json(nullptr); }

Page page_of(std::vector<Row> rows, int limit, const std::function<json(const Row&)>& map,
             const char* cursor_col = "id") {
  Page p;
  const bool more = static_cast<int>(rows.size()) > limit;
  if (more) rows.resize(static_cast<std::size_t>(limit));
  for (const auto& r : rows) p.items.push_back(map(r));
  if (more && !rows.empty()) p.next_cursor = rows.back().values.at(cursor_col).get<std::int64_t>();
  return p;
}

json model_json(const Row& r, bool with_rotor) {
  json j = {{"id", r.values.at("id")}, {"name", r.values.at("name")}, {"created_at", r.values.at("created_at")},
            {"hash", r.values.at("hash")}};
  if (with_rotor) j["rotor"] = parse_col(r.values.at("rotor"));
  return j;
}

json controller_json(const Row& r, bool with_file) {
  json j = {{"id", r.values.at("id")}, {"name", r.values.at("name")}, {"kind", r.values.at("kind")},
            {"created_at", r.values.at("created_at")}, {"hash", r.values.at("hash")}};
  if (!r.values.at("run_id").is_null()) j["run_id"] = r.values.at("run_id");
  if (with_file) j["file"] = parse_col(r.values.at("file"));
  return j;
}

json run_json(const Row& r) {
  const auto& v = r.values;
  const double done = v.at("progress_done").get<double>(), total = v.at("progress_total").get<double>();
  // An ETA is a promise about a run that is running; any other state has none.
  const std::string state = v.at("state").get<std::string>();
  const json eta = state == "running" || state == "completed" ? v.at("eta_s") : json(nullptr);
  json j = {{"id", v.at("id")},
            {"kind", v.at("kind")},
            {"state", v.at("state")},
            {"progress", {{"done", done}, {"total", total}, {"fraction", total > 0 ? done / total : 0.0}, {"eta_s", eta}}},
            {"created_at", v.at("created_at")},
            {"started_at", v.at("started_at")},
            {"finished_at", v.at("finished_at")},
            {"last_heartbeat_at", v.at("last_heartbeat_at")},
            {"params", parse_col(v.at("request")).value("params", json::object())},
            {"provenance", parse_col(v.at("provenance"))},
            {"has_result", v.at("has_result").get<std::int64_t>() != 0}};
  for (const char* k : {"model_id", "controller_id", "frf_run_id", "resumed_from_run_id", "resumed_by_run_id"})
    if (!v.at(k).is_null()) j[k] = v.at(k);
  if (!v.at("result_controller_id").is_null()) j["result_controller_id"] = v.at("result_controller_id");
  if (!v.at("error").is_null()) j["error"] = parse_col(v.at("error"));
  return j;
}

constexpr const char* kRunCols =
    "id, kind, state, request, model_id, controller_id, frf_run_id, result_controller_id, created_at, started_at, "
    "finished_at, progress_done, progress_total, eta_s, provenance, error, result IS NOT NULL AS has_result, "
    "last_heartbeat_at, resumed_from_run_id, "
    "(SELECT max(r2.id) FROM runs r2 WHERE r2.resumed_from_run_id = runs.id) AS resumed_by_run_id";

}  // namespace

json Store::insert_model(const std::string& name, const json& rotor) {
  const std::string text = rotor.dump();
  const std::string now = utc_now();
  const auto id = db_.exec("INSERT INTO models(name, created_at, rotor, hash) VALUES (?,?,?,?)",
                           {name, now, text, hash_hex(text)});
  return *model(id);
}

std::optional<json> Store::model(std::int64_t id, bool with_rotor) {
  auto rows = db_.query("SELECT * FROM models WHERE id = ?", {id});
  if (rows.empty()) return std::nullopt;
  return model_json(rows.front(), with_rotor);
}

Page Store::models(std::optional<std::int64_t> cursor, int limit) {
  auto rows = db_.query("SELECT * FROM models WHERE id < ? ORDER BY id DESC LIMIT ?",
                        {cursor.value_or(INT64_MAX), std::int64_t{limit} + 1});
  return page_of(std::move(rows), limit, [](const Row& r) { return model_json(r, false); });
}

json Store::insert_controller(const std::string& name, const std::string& kind, const json& file,
                              std::optional<std::int64_t> run_id) {
  const std::string text = file.dump();
  const auto id = db_.exec("INSERT INTO controllers(name, kind, created_at, run_id, file, hash) VALUES (?,?,?,?,?,?)",
                           {name, kind, utc_now(), opt(run_id), text, hash_hex(text)});
  return *controller(id);
}

std::optional<json> Store::controller(std::int64_t id, bool with_file) {
  // Controllers never change once stored: the ones read with their file are
  // kept, so an activation (a control action) does not queue behind the
  // database writer's commits.
  if (with_file) {
    std::lock_guard lock(controller_cache_mutex_);
    if (auto it = controller_cache_.find(id); it != controller_cache_.end()) return it->second;
  }
  auto rows = db_.query("SELECT * FROM controllers WHERE id = ?", {id});
  if (rows.empty()) return std::nullopt;
  json c = controller_json(rows.front(), with_file);
  if (with_file) {
    std::lock_guard lock(controller_cache_mutex_);
    if (controller_cache_.size() >= 256) controller_cache_.clear();
    controller_cache_.emplace(id, c);
  }
  return c;
}

std::optional<json> Store::controller_by_name(const std::string& name) {
  auto rows = db_.query("SELECT * FROM controllers WHERE name = ? ORDER BY id LIMIT 1", {name});
  if (rows.empty()) return std::nullopt;
  return controller_json(rows.front(), true);
}

Page Store::controllers(std::optional<std::int64_t> cursor, int limit) {
  auto rows = db_.query("SELECT * FROM controllers WHERE id < ? ORDER BY id DESC LIMIT ?",
                        {cursor.value_or(INT64_MAX), std::int64_t{limit} + 1});
  return page_of(std::move(rows), limit, [](const Row& r) { return controller_json(r, false); });
}

std::int64_t Store::insert_run(const NewRun& r) {
  return db_.exec(
      "INSERT INTO runs(kind, state, request, params, model_id, controller_id, frf_run_id, resumed_from_run_id, "
      "created_at, provenance) VALUES (?,'queued',?,?,?,?,?,?,?,?)",
      {r.kind, r.request.dump(), r.params.dump(), opt(r.model_id), opt(r.controller_id), opt(r.frf_run_id),
       opt(r.resumed_from_run_id), utc_now(), r.provenance.dump()});
}

std::optional<json> Store::run(std::int64_t id) {
  auto rows = db_.query(std::string("SELECT ") + kRunCols + " FROM runs WHERE id = ?", {id});
  if (rows.empty()) return std::nullopt;
  return run_json(rows.front());
}

std::optional<json> Store::run_request(std::int64_t id) {
  auto rows = db_.query("SELECT request FROM runs WHERE id = ?", {id});
  if (rows.empty()) return std::nullopt;
  return parse_col(rows.front().values.at("request"));
}

std::optional<std::string> Store::run_result(std::int64_t id) {
  auto rows = db_.query("SELECT result FROM runs WHERE id = ?", {id});
  if (rows.empty() || rows.front().values.at("result").is_null()) return std::nullopt;
  return rows.front().values.at("result").get<std::string>();
}

Page Store::runs(std::optional<std::int64_t> cursor, int limit, const std::string& state_filter) {
  std::vector<Row> rows;
  if (state_filter.empty())
    rows = db_.query(std::string("SELECT ") + kRunCols + " FROM runs WHERE id < ? ORDER BY id DESC LIMIT ?",
                     {cursor.value_or(INT64_MAX), std::int64_t{limit} + 1});
  else
    rows = db_.query(std::string("SELECT ") + kRunCols +
                         " FROM runs WHERE id < ? AND state = ? ORDER BY id DESC LIMIT ?",
                     {cursor.value_or(INT64_MAX), state_filter, std::int64_t{limit} + 1});
  return page_of(std::move(rows), limit, run_json);
}

void Store::set_run_started(std::int64_t id) {
  const std::string now = utc_now();
  db_.exec("UPDATE runs SET state = 'running', started_at = ?, last_heartbeat_at = ? WHERE id = ? AND state = 'queued'",
           {now, now, id});
}

void Store::set_heartbeat(const std::vector<std::int64_t>& ids) {
  if (ids.empty()) return;
  std::string sql = "UPDATE runs SET last_heartbeat_at = ? WHERE state = 'running' AND id IN (";
  std::vector<SqlValue> args{utc_now()};
  for (std::size_t i = 0; i < ids.size(); ++i) {
    sql += i == 0 ? "?" : ",?";
    args.emplace_back(ids[i]);
  }
  db_.exec(sql + ")", args);
}

void Store::set_run_progress(std::int64_t id, double done, double total, std::optional<double> eta_s) {
  db_.exec("UPDATE runs SET progress_done = ?, progress_total = ?, eta_s = ? WHERE id = ?",
           {done, total, eta_s ? SqlValue(*eta_s) : SqlValue(nullptr), id});
}

void Store::set_run_finished(std::int64_t id, const std::string& state, const std::optional<json>& result,
                             const std::optional<json>& error, std::optional<std::int64_t> result_controller_id) {
  db_.exec(
      "UPDATE runs SET state = ?, finished_at = ?, result = ?, error = ?, result_controller_id = ?, "
      "controller_id = COALESCE(controller_id, ?), "
      "eta_s = CASE WHEN ? = 'completed' THEN 0 ELSE NULL END WHERE id = ?",
      {state, utc_now(), result ? SqlValue(result->dump()) : SqlValue(nullptr),
       error ? SqlValue(error->dump()) : SqlValue(nullptr), opt(result_controller_id), opt(result_controller_id), state,
       id});
}

int Store::mark_interrupted() {
  return db_.exec_changes(
      "UPDATE runs SET state = 'interrupted', eta_s = NULL, "
      "error = json_object('detail', 'the daemon stopped while the run was ' || state || "
      "CASE WHEN last_heartbeat_at IS NULL THEN '' ELSE '; last heartbeat at ' || last_heartbeat_at END, "
      "'type', 'interrupted', 'last_heartbeat_at', last_heartbeat_at) "
      "WHERE state IN ('queued', 'running')",
      {});
}

void Store::insert_point(std::int64_t run_id, std::int64_t seq, const json& row) {
  db_.exec("INSERT INTO run_points(run_id, seq, row) VALUES (?,?,?)", {run_id, seq, row.dump()});
}

Page Store::points(std::int64_t run_id, std::optional<std::int64_t> cursor, int limit) {
  auto rows = db_.query("SELECT seq, row FROM run_points WHERE run_id = ? AND seq > ? ORDER BY seq LIMIT ?",
                        {run_id, cursor.value_or(-1), std::int64_t{limit} + 1});
  return page_of(
      std::move(rows), limit,
      [](const Row& r) { return json{{"seq", r.values.at("seq")}, {"row", parse_col(r.values.at("row"))}}; }, "seq");
}

std::int64_t Store::point_count(std::int64_t run_id) {
  return db_.query("SELECT count(*) AS n FROM run_points WHERE run_id = ?", {run_id})
      .front()
      .values.at("n")
      .get<std::int64_t>();
}

std::vector<json> Store::all_points(std::int64_t run_id) {
  std::vector<json> rows;
  for (const auto& r : db_.query("SELECT row FROM run_points WHERE run_id = ? ORDER BY seq", {run_id}))
    rows.push_back(parse_col(r.values.at("row")));
  return rows;
}

void Store::insert_event(std::int64_t run_id, const std::string& type, const json& data) {
  db_.exec("INSERT INTO run_events(run_id, t, type, data) VALUES (?,?,?,?)", {run_id, utc_now(), type, data.dump()});
}

std::int64_t Store::event_count(std::int64_t run_id) {
  return db_.query("SELECT count(*) AS n FROM run_events WHERE run_id = ?", {run_id})
      .front()
      .values.at("n")
      .get<std::int64_t>();
}

void Store::insert_sample_chunk(std::int64_t run_id, std::int64_t seq, int channels, int samples, double t0_s,
                                const std::vector<float>& data) {
  Blob b(data.size() * sizeof(float));
  std::memcpy(b.data(), data.data(), b.size());  // little-endian hosts only (x86-64, aarch64)
  db_.exec("INSERT INTO sample_chunks(run_id, seq, channels, samples, t0_s, data) VALUES (?,?,?,?,?,?)",
           {run_id, seq, std::int64_t{channels}, std::int64_t{samples}, t0_s, std::move(b)});
}

std::vector<Store::SampleChunk> Store::sample_chunks(std::int64_t run_id) {
  std::vector<SampleChunk> out;
  for (const auto& r : db_.query("SELECT * FROM sample_chunks WHERE run_id = ? ORDER BY seq", {run_id})) {
    SampleChunk c;
    c.channels = r.values.at("channels").get<int>();
    c.samples = r.values.at("samples").get<int>();
    c.t0_s = r.values.at("t0_s").get<double>();
    if (const Blob* b = r.blob("data")) {
      c.data.resize(b->size() / sizeof(float));
      std::memcpy(c.data.data(), b->data(), c.data.size() * sizeof(float));
    }
    out.push_back(std::move(c));
  }
  return out;
}

std::int64_t Store::insert_token(const std::string& token_hash, const std::string& role) {
  return db_.exec("INSERT INTO tokens(hash, role, created_at) VALUES (?,?,?)", {token_hash, role, utc_now()});
}

std::optional<std::string> Store::token_role(const std::string& token_hash) {
  auto t = token(token_hash);
  if (!t || t->revoked) return std::nullopt;
  return t->role;
}

std::optional<Store::TokenRecord> Store::token(const std::string& token_hash) {
  auto rows = db_.query("SELECT id, role, revoked_at FROM tokens WHERE hash = ?", {token_hash});
  if (rows.empty()) return std::nullopt;
  const auto& v = rows.front().values;
  return TokenRecord{v.at("id").get<std::int64_t>(), v.at("role").get<std::string>(), !v.at("revoked_at").is_null()};
}

void Store::touch_token(std::int64_t id) {
  db_.exec("UPDATE tokens SET last_used_at = ? WHERE id = ?", {utc_now(), id});
}

namespace {
json token_json(const Row& r) {
  const auto& v = r.values;
  return {{"id", v.at("id")},           {"role", v.at("role")},         {"created_at", v.at("created_at")},
          {"last_used_at", v.at("last_used_at")}, {"revoked_at", v.at("revoked_at")},
          {"revoked", !v.at("revoked_at").is_null()}};
}
constexpr const char* kTokenCols = "id, role, created_at, last_used_at, revoked_at";
}  // namespace

std::optional<json> Store::token_info(std::int64_t id) {
  auto rows = db_.query(std::string("SELECT ") + kTokenCols + " FROM tokens WHERE id = ?", {id});
  if (rows.empty()) return std::nullopt;
  return token_json(rows.front());
}

Page Store::tokens(std::optional<std::int64_t> cursor, int limit) {
  auto rows = db_.query(std::string("SELECT ") + kTokenCols + " FROM tokens WHERE id < ? ORDER BY id DESC LIMIT ?",
                        {cursor.value_or(INT64_MAX), std::int64_t{limit} + 1});
  return page_of(std::move(rows), limit, token_json);
}

std::optional<json> Store::revoke_token(std::int64_t id) {
  db_.exec("UPDATE tokens SET revoked_at = ? WHERE id = ? AND revoked_at IS NULL", {utc_now(), id});
  return token_info(id);
}

void Store::insert_token_audit(const TokenAudit& a) {
  db_.exec("INSERT INTO token_audit(t, outcome, remote, token_id, fingerprint, method, path, detail) "
           "VALUES (?,?,?,?,?,?,?,?)",
           {utc_now(), a.outcome, a.remote, opt(a.token_id), a.fingerprint, a.method, a.path, a.detail});
}

Page Store::token_audit(std::optional<std::int64_t> cursor, int limit) {
  auto rows = db_.query("SELECT * FROM token_audit WHERE id < ? ORDER BY id DESC LIMIT ?",
                        {cursor.value_or(INT64_MAX), std::int64_t{limit} + 1});
  return page_of(std::move(rows), limit, [](const Row& r) { return r.values; });
}

std::optional<Store::StoredResponse> Store::idempotent(const std::string& key) {
  auto rows = db_.query("SELECT * FROM idempotency_keys WHERE key = ?", {key});
  if (rows.empty()) return std::nullopt;
  const auto& v = rows.front().values;
  StoredResponse r;
  r.body_hash = v.at("body_hash").get<std::string>();
  r.status = v.at("status").get<int>();
  r.location = v.at("location").is_null() ? "" : v.at("location").get<std::string>();
  r.body = v.at("body").get<std::string>();
  return r;
}

bool Store::store_idempotent(const std::string& key, const StoredResponse& r) {
  return db_.exec_changes(
             "INSERT OR IGNORE INTO idempotency_keys(key, body_hash, status, location, body, created_at) "
             "VALUES (?,?,?,?,?,?)",
             {key, r.body_hash, std::int64_t{r.status}, r.location, r.body, utc_now()}) == 1;
}

namespace {

json rig_event_json(const Row& r) {
  const auto& v = r.values;
  return {{"id", v.at("id")},           {"t", v.at("t")},
          {"kind", v.at("kind")},       {"severity", v.at("severity")},
          {"speed_rpm", v.at("speed_rpm")}, {"controller_id", v.at("controller_id")},
          {"controller", v.at("controller")}, {"cause", v.at("cause")},
          {"detail", parse_col(v.at("detail"))}};
}

}  // namespace

json Store::insert_rig_event(const RigEvent& e) {
  std::vector<SqlValue> params{utc_now(), e.kind, e.severity};
  if (e.speed_rpm) params.emplace_back(*e.speed_rpm);
  else params.emplace_back(nullptr);
  params.push_back(opt(e.controller_id));
  if (e.controller.empty()) params.emplace_back(nullptr);
  else params.emplace_back(e.controller);
  if (e.cause.empty()) params.emplace_back(nullptr);
  else params.emplace_back(e.cause);
  params.emplace_back(e.detail.dump());
  const auto id = db_.exec(
      "INSERT INTO rig_events(t, kind, severity, speed_rpm, controller_id, controller, cause, detail) "
      "VALUES (?,?,?,?,?,?,?,?)",
      params);
  auto rows = db_.query("SELECT * FROM rig_events WHERE id = ?", {id});
  return rig_event_json(rows.front());
}

Page Store::rig_events(std::optional<std::int64_t> cursor, int limit, const std::string& min_severity) {
  std::string where = "id < ?";
  if (min_severity == "warning") where += " AND severity IN ('warning','alarm')";
  else if (min_severity == "alarm") where += " AND severity = 'alarm'";
  auto rows = db_.query("SELECT * FROM rig_events WHERE " + where + " ORDER BY id DESC LIMIT ?",
                        {cursor.value_or(INT64_MAX), std::int64_t{limit} + 1});
  return page_of(std::move(rows), limit, rig_event_json);
}

}  // namespace amb::daemon
