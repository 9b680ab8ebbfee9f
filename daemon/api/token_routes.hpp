// Bearer tokens over REST (operator): list them (never the secret nor its
// hash), revoke one, read the audit of failed attempts. Router::authenticate,
// which every protected route runs, lives beside them in token_routes.cpp.
#pragma once

#include <map>
#include <string>

#include "daemon/api/http_types.hpp"

namespace amb::daemon {

struct Services;

/// GET /api/v1/tokens: {items:[{id, role, created_at, last_used_at, revoked_at, revoked}], next_cursor}.
Response list_tokens(const Request& req, Services& s, const std::map<std::string, std::string>& params);
/// POST /api/v1/tokens/{id}/revoke: 200 the token as listed (revoked once; again is a no-op); 404.
Response revoke_token(const Request& req, Services& s, const std::map<std::string, std::string>& params);
/// GET /api/v1/tokens/audit: failed attempts, throttles, tokens created and revoked, newest first.
Response token_audit(const Request& req, Services& s, const std::map<std::string, std::string>& params);

/// The first 12 hex digits of hash_hex(token): names an attempt without storing the token.
std::string token_fingerprint(const std::string& token_hash);

}  // namespace amb::daemon
