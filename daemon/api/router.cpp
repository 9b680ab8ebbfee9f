#include "daemon/api/router.hpp"

#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <sstream>
#include <string_view>

#include "daemon/api/csv.hpp"
#include "daemon/api/request_params.hpp"
#include "daemon/api/cascade_routes.hpp"
#include "daemon/api/rig_routes.hpp"
#include "daemon/api/token_routes.hpp"
#include "rt/core/error.hpp"
#include "app/codec/design_commands.hpp"
#include "app/codec/model_commands.hpp"
#include "app/codec/model_json.hpp"
#include "app/codec/schema.hpp"

namespace amb::daemon {

const std::map<std::string, std::string_view>& embedded_openapi();

using nlohmann::json;

const char* to_string(Role r) {
  switch (r) {
    case Role::kViewer: return "viewer";
    case Role::kOperator: return "operator";
    default: return "none";
  }
}

bool match_pattern(const std::string& pattern, const std::string& path, PathParams& params) {
  // Segment by segment on views: a route that does not match allocates
  // nothing (every request is tried against the route table, twice).
  const std::string_view a(pattern), b(path);
  std::size_t i = 0, j = 0;
  PathParams p;
  while (i < a.size() && j < b.size()) {
    if (a[i] != '/' || b[j] != '/') return false;
    std::size_t ie = a.find('/', i + 1), je = b.find('/', j + 1);
    if (ie == std::string_view::npos) ie = a.size();
    if (je == std::string_view::npos) je = b.size();
    const std::string_view pa = a.substr(i + 1, ie - i - 1), pb = b.substr(j + 1, je - j - 1);
    if (pa.size() > 1 && pa.front() == '{' && pa.back() == '}') {
      if (pb.empty()) return false;
      p[std::string(pa.substr(1, pa.size() - 2))] = std::string(pb);
    } else if (pa != pb) {
      return false;
    }
    i = ie;
    j = je;
  }
  if (i != a.size() || j != b.size()) return false;
  params = std::move(p);
  return true;
}

namespace {

constexpr double kRpmLimit = 10000.0;
// What one model GET may ask of the compute lane (docs/API.md). A Campbell
// point is a closed-loop eigenproblem of the whole design plant; 400 of them
// are seconds of one core, 2000 were minutes.
constexpr double kModelMaxRpm = 30000.0;
constexpr int kCampbellMaxPoints = 400;
constexpr int kModesMaxCount = 64;

Response created(const json& body, const std::string& location) {
  Response r = json_response(201, body);
  r.headers.emplace_back("Location", location);
  return r;
}

// ---- handlers --------------------------------------------------------------

Response health(const Request&, Services& s, const PathParams&) {
  return json_response(200, {{"status", "ok"},
                             {"version", s.options.version},
                             {"rig", {{"lifecycle", s.rig.lifecycle()}}},
                             {"database", s.store.db().is_open() ? "ok" : "closed"}});
}

Response openapi(const Request&, Services&, const PathParams&) {
  Response r;
  r.body = std::string(embedded_openapi().at("openapi.json"));
  return r;
}

Response list_models(const Request& req, Services& s, const PathParams&) {
  return json_response(200, page_json(s.store.models(cursor_query(req), limit_query(req))));
}

Response create_model(const Request& req, Services& s, const PathParams&) {
  const json body = parse_body(req);
  codec::validate_schema("api_model_create", body);
  json rotor;
  if (body.contains("preset")) {
    rotor = codec::run_model_command("preset", {{"preset", body.at("preset")}});
  } else {
    rotor = codec::to_json(codec::rotor_from_json(body.at("rotor"), "/rotor"));
  }
  const json m = s.store.insert_model(body.at("name").get<std::string>(), rotor);
  return created(m, "/api/v1/models/" + std::to_string(m.at("id").get<std::int64_t>()));
}

Response get_model(const Request&, Services& s, const PathParams& p) {
  return json_response(200, get_model_or_404(s, id_param(p)));
}

Response model_modes(const Request& req, Services& s, const PathParams& p) {
  const json m = get_model_or_404(s, id_param(p));
  json r = {{"rotor", m.at("rotor")}};
  r["speed_rpm"] = number_query(req, "speed_rpm", 0, 0, kModelMaxRpm);
  if (req.has_query("count")) r["count"] = static_cast<int>(number_query(req, "count", 8, 1, kModesMaxCount));
  r["shapes"] = choice_query(req, "shapes", "false", {"true", "false"}) == "true";
  r["boundary"] = choice_query(req, "boundary", "free-free", {"free-free", "supported", "amb-levitated"});
  return json_response(200, codec::run_model_command("modes", r));
}

Response model_campbell(const Request& req, Services& s, const PathParams& p) {
  const json m = get_model_or_404(s, id_param(p));
  const double max_rpm = number_query(req, "max_rpm", 12000, 1, kModelMaxRpm);
  const int points = static_cast<int>(number_query(req, "points", 61, 2, kCampbellMaxPoints));
  json r = {{"rotor", m.at("rotor")}, {"speed_range", {{"from_rpm", 0}, {"to_rpm", max_rpm}, {"count", points}}}};
  return json_response(200, codec::run_design_command("campbell-cl", r));
}

Response list_controllers(const Request& req, Services& s, const PathParams&) {
  return json_response(200, page_json(s.store.controllers(cursor_query(req), limit_query(req))));
}

Response create_controller(const Request& req, Services& s, const PathParams&) {
  const json body = parse_body(req);
  const design::rotor::Controller f = codec::controller_from_json(body);
  const json c = s.store.insert_controller(f.name.empty() ? "uploaded " + f.kind : f.name, f.kind, body, std::nullopt);
  return created(c, "/api/v1/controllers/" + std::to_string(c.at("id").get<std::int64_t>()));
}

Response get_controller(const Request&, Services& s, const PathParams& p) {
  return json_response(200, get_controller_or_404(s, id_param(p)));
}

Response list_runs(const Request& req, Services& s, const PathParams&) {
  std::string state;
  if (auto it = req.query.find("state"); it != req.query.end()) state = it->second;
  return json_response(200, page_json(s.store.runs(cursor_query(req), limit_query(req), state)));
}

/// 202 + Location for a run just queued or started (start, resume); a full
/// queue is 429 with Retry-After.
Response accepted_run(const std::function<json()>& start) {
  try {
    const json run = start();
    Response r = json_response(202, run);
    r.headers.emplace_back("Location", "/api/v1/runs/" + std::to_string(run.at("id").get<std::int64_t>()));
    return r;
  } catch (const QueueFull& e) {
    Response r = problem_response(e.status(), e.title(), e.what(), e.pointer(), e.extra());
    r.headers.emplace_back("Retry-After", std::to_string(e.retry_after_s()));
    return r;
  }
}

Response start_run(const Request& req, Services& s, const PathParams&) {
  const json body = parse_body(req);
  return accepted_run([&] { return s.runs.start(body); });
}

Response resume_run(const Request&, Services& s, const PathParams& p) {
  const std::int64_t id = id_param(p);
  return accepted_run([&] { return s.runs.resume(id); });
}

Response get_run(const Request&, Services& s, const PathParams& p) {
  return json_response(200, get_run_or_404(s, id_param(p)));
}

Response abort_run(const Request&, Services& s, const PathParams& p) {
  return json_response(202, s.runs.abort(id_param(p)));
}

Response run_result(const Request& req, Services& s, const PathParams& p) {
  const std::int64_t id = id_param(p);
  const json run = get_run_or_404(s, id);
  const std::string format = req.query.count("format") ? req.query.at("format") : "json";
  if (format != "json" && format != "csv")
    throw ApiError(400, "Bad query parameter", "format is json or csv", "", {{"parameter", "format"}});
  auto text = s.store.run_result(id);
  if (format == "csv" && s.store.point_count(id) > 0 && (text || run.at("state") != "completed")) {
    // The main table of a point-emitting run is its rows.
    std::vector<json> rows;
    std::optional<std::int64_t> cursor;
    for (;;) {
      auto page = s.store.points(id, cursor, 500);
      for (auto& it : page.items) rows.push_back(std::move(it["row"]));
      if (!page.next_cursor) break;
      cursor = page.next_cursor;
    }
    Response r;
    r.content_type = "text/csv";
    r.body = rows_to_csv(rows);
    return r;
  }
  if (!text)
    throw ApiError(409, "No result", "run " + std::to_string(id) + " is " + run.at("state").get<std::string>() +
                                         " and has no result", "", {{"state", run.at("state")}});
  Response r;
  if (format == "csv") {
    r.content_type = "text/csv";
    r.body = result_to_csv(json::parse(*text));
  } else {
    r.body = *text;
  }
  return r;
}

Response run_points(const Request& req, Services& s, const PathParams& p) {
  const std::int64_t id = id_param(p);
  get_run_or_404(s, id);
  return json_response(200, page_json(s.store.points(id, cursor_query(req), limit_query(req))));
}

Response run_samples(const Request& req, Services& s, const PathParams& p) {
  const std::int64_t id = id_param(p);
  const json run = get_run_or_404(s, id);
  const std::string format = req.query.count("format") ? req.query.at("format") : "csv";
  if (format != "csv" && format != "binary")
    throw ApiError(400, "Bad query parameter", "format is csv or binary", "", {{"parameter", "format"}});
  const auto chunks = s.store.sample_chunks(id);
  if (chunks.empty()) throw ApiError(404, "No samples", "run " + std::to_string(id) + " kept no samples");
  json channels = json::array({"t_s", "speed_rpm", "amb1_x_um", "amb1_y_um", "disk_x_um", "disk_y_um", "amb2_x_um",
                               "amb2_y_um", "i_ax_A", "i_ay_A", "i_bx_A", "i_by_A"});
  const int nc = chunks.front().channels;
  std::size_t total = 0;
  for (const auto& c : chunks) total += static_cast<std::size_t>(c.samples);
  Response r;
  const double t0 = chunks.front().t0_s;
  if (format == "binary") {
    r.content_type = "application/octet-stream";
    r.body.reserve(total * static_cast<std::size_t>(nc) * sizeof(float));
    for (const auto& c : chunks) {
      for (int i = 0; i < c.samples; ++i) {
        for (int k = 0; k < nc; ++k) {
          float v = c.data[static_cast<std::size_t>(i * nc + k)];
          if (k == 0) v = static_cast<float>(c.t0_s - t0 + v);
          r.body.append(reinterpret_cast<const char*>(&v), sizeof v);
        }
      }
    }
    std::string names;
    for (const auto& ch : channels) names += (names.empty() ? "" : ",") + ch.get<std::string>();
    r.headers.emplace_back("X-Amb-Channels", names);
    r.headers.emplace_back("X-Amb-Samples", std::to_string(total));
    r.headers.emplace_back("X-Amb-T0-S", json(t0).dump());
    return r;
  }
  r.content_type = "text/csv";
  std::string out;
  for (std::size_t k = 0; k < channels.size(); ++k) out += (k ? "," : "") + channels[k].get<std::string>();
  out += "\n";
  char buf[64];
  for (const auto& c : chunks) {
    for (int i = 0; i < c.samples; ++i) {
      for (int k = 0; k < nc; ++k) {
        const double v = c.data[static_cast<std::size_t>(i * nc + k)];
        std::snprintf(buf, sizeof buf, k == 0 ? "%.6f" : ",%.7g", k == 0 ? c.t0_s + v : v);
        out += buf;
      }
      out += "\n";
    }
  }
  r.body = std::move(out);
  return r;
}

Response stream_without_upgrade(const Request&, Services&, const PathParams&) {
  Response r = problem_response(426, "Upgrade required", "/api/v1/stream is a WebSocket endpoint");
  r.headers.emplace_back("Upgrade", "websocket");
  return r;
}

Response whoami(const Request& req, Services& s, const PathParams&) {
  Response err;
  auto role = Router::authenticate(req, s, err);
  return json_response(200, {{"role", to_string(role.value_or(Role::kNone))}, {"auth", s.options.auth_required}});
}

// ---- static files ------------------------------------------------------------

std::string mime_type(const std::string& ext) {
  static const std::map<std::string, std::string> m = {
      {".html", "text/html; charset=utf-8"}, {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"}, {".css", "text/css; charset=utf-8"},
      {".json", "application/json"}, {".svg", "image/svg+xml"}, {".png", "image/png"},
      {".ico", "image/x-icon"}, {".txt", "text/plain; charset=utf-8"}, {".md", "text/markdown; charset=utf-8"},
      {".map", "application/json"}, {".woff2", "font/woff2"}};
  auto it = m.find(ext);
  return it == m.end() ? "application/octet-stream" : it->second;
}

Response static_file(const Request& req, Services& s) {
  namespace fs = std::filesystem;
  if (req.method != "GET" && req.method != "HEAD")
    return problem_response(405, "Method not allowed", "static files are GET only");
  if (s.options.web_dir.empty()) return problem_response(404, "Not found", "no web directory is served");
  std::string rel = req.path == "/" ? "/index.html" : req.path;
  if (rel.find("..") != std::string::npos || rel.find('\0') != std::string::npos)
    return problem_response(404, "Not found", "no such file");
  std::error_code ec;
  const fs::path root = fs::weakly_canonical(fs::path(s.options.web_dir), ec);
  fs::path file = fs::weakly_canonical(root / rel.substr(1), ec);
  if (ec || file.string().compare(0, root.string().size(), root.string()) != 0)
    return problem_response(404, "Not found", "no such file");
  if (fs::is_directory(file, ec)) file /= "index.html";
  std::ifstream in(file, std::ios::binary);
  if (!in) return problem_response(404, "Not found", "no such file: " + rel);
  std::ostringstream os;
  os << in.rdbuf();
  Response r;
  r.content_type = mime_type(file.extension().string());
  r.body = os.str();
  return r;
}

}  // namespace

Router::Router() {
  codec::precompile_schemas();  // no handler compiles a schema (under its lock) on a first request
  const Role V = Role::kViewer, O = Role::kOperator, N = Role::kNone;
  const Lane C = Lane::kCompute, I = Lane::kInline;
  routes_ = {
      {"GET", "/api/v1/health", N, health, I},
      {"GET", "/api/v1/openapi.json", N, openapi, I},
      {"GET", "/api/v1/whoami", V, whoami, I},
      {"GET", "/api/v1/rig", V, rig_state, I},
      {"POST", "/api/v1/rig/commands", O, rig_command},
      {"GET", "/api/v1/models", V, list_models},
      {"POST", "/api/v1/models", O, create_model, C},
      {"GET", "/api/v1/models/{id}", V, get_model},
      {"GET", "/api/v1/models/{id}/modes", V, model_modes, C},
      {"GET", "/api/v1/models/{id}/campbell", V, model_campbell, C},
      {"GET", "/api/v1/controllers", V, list_controllers},
      {"POST", "/api/v1/controllers", O, create_controller, C},
      {"GET", "/api/v1/controllers/{id}", V, get_controller},
      // A swap is a rig command (DESIGN.md section 8): control lane; its checks run on the activation
      // service's thread and the response is deferred, so the lane thread is free at once.
      {"POST", "/api/v1/controllers/{id}/activate", O, activate_controller},
      {"GET", "/api/v1/activations/{id}", V, get_activation},
      {"GET", "/api/v1/rig/profile", V, rig_profile},
      {"PUT", "/api/v1/rig/profile", O, set_rig_profile},
      {"GET", "/api/v1/events", V, list_events},
      {"GET", "/api/v1/runs", V, list_runs},
      {"POST", "/api/v1/runs", O, start_run, C},
      {"GET", "/api/v1/runs/{id}", V, get_run},
      {"POST", "/api/v1/runs/{id}/abort", O, abort_run},
      {"POST", "/api/v1/runs/{id}/resume", O, resume_run, C},
      {"GET", "/api/v1/runs/{id}/result", V, run_result, C},
      {"GET", "/api/v1/runs/{id}/points", V, run_points, C},
      {"GET", "/api/v1/runs/{id}/samples", V, run_samples, C},
      {"GET", "/api/v1/runs/{id}/cascade", V, run_cascade, C},
      {"GET", "/api/v1/stream", V, stream_without_upgrade},
      {"GET", "/api/v1/tokens", O, list_tokens},
      {"GET", "/api/v1/tokens/audit", O, token_audit},
      {"POST", "/api/v1/tokens/{id}/revoke", O, revoke_token},
  };
}

Response Router::handle(const Request& req, Services& s) const {
  try {
    return dispatch(req, s);
  } catch (const ApiError& e) {
    Response r = problem_response(e.status(), e.title(), e.what(), e.pointer(), e.extra());
    if (e.extra().contains("retry_after_s"))
      r.headers.emplace_back("Retry-After", std::to_string(e.extra().at("retry_after_s").get<int>()));
    return r;
  } catch (const ConfigError& e) {
    return problem_response(422, "Invalid request", e.detail(), e.field());
  } catch (const NumericError& e) {
    return problem_response(422, "Numerical failure", e.what());
  } catch (const StorageError& e) {
    return problem_response(503, "Storage unavailable", e.what());
  } catch (const std::exception& e) {
    return problem_response(500, "Internal error", e.what());
  }
}

const Route* Router::find_route(const Request& req, PathParams& params, std::string& allow) const {
  for (const auto& r : routes_) {
    PathParams p;
    if (!match_pattern(r.pattern, req.path, p)) continue;
    if (r.method == req.method || (req.method == "HEAD" && r.method == "GET")) {
      params = std::move(p);
      return &r;
    }
    allow += (allow.empty() ? "" : ", ") + r.method;
  }
  return nullptr;
}

Lane Router::lane(const Request& req) const {
  if (req.path.compare(0, 5, "/api/") != 0) return Lane::kControl;
  PathParams params;
  std::string allow;
  const Route* route = find_route(req, params, allow);
  return route == nullptr ? Lane::kControl : route->lane;
}

Response Router::dispatch(const Request& req, Services& s) const {
  if (req.path.compare(0, 5, "/api/") != 0) return static_file(req, s);
  PathParams params;
  std::string allow;
  const Route* route = find_route(req, params, allow);
  if (route == nullptr) {
    if (!allow.empty()) {
      Response r = problem_response(405, "Method not allowed", req.method + " " + req.path + "; allowed: " + allow);
      r.headers.emplace_back("Allow", allow);
      return r;
    }
    return problem_response(404, "Not found", "no route " + req.path);
  }
  if (route->role != Role::kNone) {
    Response err;
    auto role = authenticate(req, s, err);
    if (!role) return err;
    if (static_cast<int>(*role) < static_cast<int>(route->role))
      return problem_response(403, "Forbidden", "this needs the operator role; the token is " +
                                                    std::string(to_string(*role)));
  }
  if (req.body.size() > s.options.body_limit)
    return problem_response(413, "Payload too large",
                            "the body limit is " + std::to_string(s.options.body_limit) + " bytes");
  if (req.method == "POST" && !is_json_media_type(req.header("content-type"))) {
    const std::string ct = req.header("content-type");
    return problem_response(415, "Unsupported media type",
                            ct.empty() ? "every POST says Content-Type: application/json, also one without a body"
                                       : "POST bodies are application/json, not " + ct);
  }
  const std::string key = req.method == "POST" ? req.header("idempotency-key") : std::string();
  if (!key.empty()) {
    if (key.size() > 200) return problem_response(400, "Bad Idempotency-Key", "at most 200 characters");
    const std::string body_hash = hash_hex(req.method + " " + req.path + "\n" + req.body);
    if (auto prev = s.store.idempotent(key)) {
      if (prev->body_hash != body_hash)
        return problem_response(422, "Idempotency-Key reused",
                                "this Idempotency-Key was used with another request body or path");
      Response r;
      r.status = prev->status;
      r.body = prev->body;
      if (!prev->location.empty()) r.headers.emplace_back("Location", prev->location);
      r.headers.emplace_back("Idempotent-Replayed", "true");
      return r;
    }
    Response r = route->handler(req, s, params);
    auto remember = [&store = s.store, key, body_hash](const Response& out) {
      if (out.status >= 200 && out.status < 300)
        store.store_idempotent(key, {body_hash, out.status, out.header("Location"), out.body});
    };
    if (r.defer) {
      r.defer = [inner = std::move(r.defer), remember](std::function<void(Response)> complete) {
        inner([complete, remember](Response out) {
          remember(out);
          complete(std::move(out));
        });
      };
      return r;
    }
    remember(r);
    return r;
  }
  return route->handler(req, s, params);
}

}  // namespace amb::daemon
