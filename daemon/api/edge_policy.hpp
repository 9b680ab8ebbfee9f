// Browser safety at the edge, with or without --auth.
//
// ambd binds loopback and, without --auth, treats every caller as operator.
// A browser is the one caller that must not be trusted that way: any page
// it shows (another localhost port, a site on the internet) can send
// requests to 127.0.0.1. Two attacks follow, and two headers stop them:
//  - DNS rebinding: evil.example resolves to 127.0.0.1 after the page loaded,
//    so the page is "same origin" with the daemon and can read its answers.
//    The browser still sends `Host: evil.example`; only loopback names, the
//    bind address and hosts the operator configured are served (421).
//  - Cross-site requests: fetch(..., {mode: 'no-cors'}) sends a POST (with a
//    text/plain body, or none) and ignores the answer; a WebSocket opens to
//    any origin. Browsers always send `Origin` on both. Only the daemon's own
//    origin (a loopback or allowed host on its own port, or exactly the Host
//    the request was sent to) and configured origins pass (403). Requests
//    without Origin (curl, Python, other programs) pass: they are not run by
//    a page, unless the browser's fetch metadata says they are a cross-site
//    or same-site subresource (`Sec-Fetch-Site`, an <img> or <script> GET:
//    403; a navigation, a link followed to the dashboard, passes).
// The router adds the third guard, that every POST says application/json
// (415), which a no-cors request cannot. No CORS header is ever sent, so a
// cross-origin page cannot read an answer either.
//
// Pure functions of the request and the policy, used by the HTTP server on
// every request and on the WebSocket upgrade before it is accepted.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "daemon/api/http_types.hpp"

namespace amb::daemon {

struct EdgePolicy {
  std::uint16_t port = 0;                    ///< the daemon's own port
  std::vector<std::string> allowed_hosts;    ///< extra Host names or addresses ("rig.lab.example"), any port
  std::vector<std::string> allowed_origins;  ///< exact origins ("https://dash.lab.example:8443")
};

struct HostPort {
  std::string host;                  ///< lower case; IPv6 without brackets ("::1")
  std::optional<std::uint16_t> port;
};

/// "127.0.0.1:8080", "[::1]", "LocalHost" -> parts; nullopt when malformed.
std::optional<HostPort> parse_host_header(std::string_view value);
/// "http://127.0.0.1:8080" -> scheme, host, port (the scheme's default when
/// absent); nullopt for "null", paths, userinfo or other schemes than http(s).
struct Origin {
  std::string scheme;
  HostPort host;
};
std::optional<Origin> parse_origin(std::string_view value);

/// localhost, 127.0.0.0/8, ::1.
bool is_loopback_host(const std::string& host);

/// The refusal for a request a browser page must not make, or nullopt:
/// 400 without Host, 421 for a Host not served, 403 for a foreign Origin or
/// a cross-site subresource.
std::optional<Response> refuse_cross_site(const Request& req, const EdgePolicy& policy);

}  // namespace amb::daemon
