#include "daemon/api/token_routes.hpp"

#include <cstdio>

#include "daemon/api/request_params.hpp"
#include "daemon/api/router.hpp"

namespace amb::daemon {

using nlohmann::json;

std::string token_fingerprint(const std::string& token_hash) { return token_hash.substr(0, 12); }

namespace {

std::string bearer_token(const Request& req, bool allow_query_token) {
  const std::string h = req.header("authorization");
  if (h.size() > 7 && (h.compare(0, 7, "Bearer ") == 0 || h.compare(0, 7, "bearer ") == 0)) return h.substr(7);
  if (allow_query_token)
    if (auto it = req.query.find("access_token"); it != req.query.end()) return it->second;
  return {};
}

Response unauthorized(const std::string& detail, const char* challenge) {
  Response r = problem_response(401, "Unauthorized", detail);
  r.headers.emplace_back("WWW-Authenticate", challenge);
  return r;
}

// A failed attempt is written down twice: a stderr line for whoever watches
// the daemon, a token_audit row for whoever audits it later. A throttle that
// starts is written once, not once per refused attempt (that would turn the
// guesser's rate into our write rate).
void record_failed_token(const Request& req, Services& s, const std::string& client, const std::string& hash,
                         const std::optional<Store::TokenRecord>& known) {
  const std::string outcome = known ? "revoked_token" : "unknown_token";
  const std::string fp = token_fingerprint(hash);
  const std::string which = known ? outcome + " id " + std::to_string(known->id) : outcome;
  std::fprintf(stderr, "ambd: token refused (%s) from %s: %s %s, fingerprint %s\n", which.c_str(), client.c_str(),
               req.method.c_str(), req.path.c_str(), fp.c_str());
  const bool throttle_starts = s.token_guard->record_failure(client);
  const auto& o = s.token_guard->options();
  const std::string throttle_detail = std::to_string(o.max_failures) + " failed attempts in " +
                                      std::to_string(o.window.count()) + " s: further tokens refused (429)";
  if (throttle_starts) std::fprintf(stderr, "ambd: throttling tokens from %s: %s\n", client.c_str(), throttle_detail.c_str());
  try {
    s.store.insert_token_audit({outcome, client, known ? std::optional(known->id) : std::nullopt, fp, req.method,
                                req.path, ""});
    if (throttle_starts) s.store.insert_token_audit({"throttled", client, std::nullopt, "", "", "", throttle_detail});
  } catch (const std::exception& e) {
    std::fprintf(stderr, "ambd: token audit not stored: %s\n", e.what());
  }
}

}  // namespace

std::optional<Role> Router::authenticate(const Request& req, Services& s, Response& error, bool allow_query_token) {
  if (!s.options.auth_required) return Role::kOperator;
  const std::string token = bearer_token(req, allow_query_token);
  if (token.empty()) {
    error = unauthorized(req.query.count("access_token") != 0
                             ? "?access_token= is taken on the WebSocket upgrade only; send Authorization: Bearer TOKEN"
                             : "a bearer token is required (Authorization: Bearer TOKEN)",
                         "Bearer");
    return std::nullopt;
  }
  const std::string client = req.remote_address.empty() ? "unknown" : req.remote_address;
  if (const int wait_s = s.token_guard->retry_after_s(client); wait_s > 0) {
    error = problem_response(429, "Too many failed token attempts",
                             "too many wrong tokens from " + client + "; try again in " + std::to_string(wait_s) + " s",
                             "", {{"retry_after_s", wait_s}});
    error.headers.emplace_back("Retry-After", std::to_string(wait_s));
    return std::nullopt;
  }
  const std::string hash = hash_hex(token);
  const auto known = s.store.token(hash);
  if (!known || known->revoked) {
    record_failed_token(req, s, client, hash, known);
    error = unauthorized(known ? "this token was revoked" : "unknown token", "Bearer error=\"invalid_token\"");
    return std::nullopt;
  }
  if (s.token_guard->touch_due(known->id)) s.store.touch_token(known->id);
  return known->role == "operator" ? Role::kOperator : Role::kViewer;
}

Response list_tokens(const Request& req, Services& s, const std::map<std::string, std::string>&) {
  return json_response(200, page_json(s.store.tokens(cursor_query(req), limit_query(req))));
}

Response revoke_token(const Request& req, Services& s, const std::map<std::string, std::string>& p) {
  const std::int64_t id = id_param(p);
  const auto before = s.store.token_info(id);
  if (!before) throw ApiError(404, "Not found", "no token " + std::to_string(id));
  const auto after = s.store.revoke_token(id);
  if (!before->at("revoked").get<bool>()) {
    s.store.insert_token_audit({"revoked", req.remote_address.empty() ? "unknown" : req.remote_address, id, "",
                                req.method, req.path, "revoked over REST"});
    std::fprintf(stderr, "ambd: token %lld revoked over REST\n", static_cast<long long>(id));
  }
  return json_response(200, *after);
}

Response token_audit(const Request& req, Services& s, const std::map<std::string, std::string>&) {
  return json_response(200, page_json(s.store.token_audit(cursor_query(req), limit_query(req))));
}

}  // namespace amb::daemon
