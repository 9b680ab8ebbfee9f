#include "daemon/api/edge_policy.hpp"

#include <arpa/inet.h>

#include <algorithm>
#include <cctype>
#include <cstring>

namespace amb::daemon {

namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  for (auto& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

std::optional<std::uint16_t> parse_port(std::string_view s) {
  if (s.empty() || s.size() > 5 || s.find_first_not_of("0123456789") != std::string_view::npos) return std::nullopt;
  const unsigned long v = std::stoul(std::string(s));
  if (v == 0 || v > 65535) return std::nullopt;
  return static_cast<std::uint16_t>(v);
}

bool plausible_name(const std::string& h) {
  if (h.empty() || h.size() > 253) return false;
  return std::all_of(h.begin(), h.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '.' || c == '_';
  });
}

std::string strip_brackets(std::string h) {
  if (h.size() >= 2 && h.front() == '[' && h.back() == ']') return h.substr(1, h.size() - 2);
  return h;
}

bool host_allowed(const std::string& host, const EdgePolicy& p) {
  if (is_loopback_host(host)) return true;
  return std::any_of(p.allowed_hosts.begin(), p.allowed_hosts.end(),
                     [&](const std::string& a) { return strip_brackets(lower(a)) == host; });
}

std::uint16_t default_port(const std::string& scheme) { return scheme == "https" ? 443 : 80; }

std::string shown_host(const HostPort& h) {
  const std::string name = h.host.find(':') != std::string::npos ? "[" + h.host + "]" : h.host;
  return h.port ? name + ":" + std::to_string(*h.port) : name;
}

bool origin_allowed(const std::string& raw, const HostPort& host, const EdgePolicy& p) {
  std::string norm = lower(trim(raw));
  while (!norm.empty() && norm.back() == '/') norm.pop_back();
  for (const auto& a : p.allowed_origins) {
    std::string na = lower(trim(a));
    while (!na.empty() && na.back() == '/') na.pop_back();
    if (na == norm) return true;
  }
  const auto o = parse_origin(raw);
  if (!o || !host_allowed(o->host.host, p)) return false;
  const std::uint16_t port = o->host.port.value_or(default_port(o->scheme));
  if (port == p.port) return true;
  // Same origin as the request itself: the page was served from the Host
  // it sends to (a port mapped by a container or a proxy).
  return o->host.host == host.host && port == host.port.value_or(default_port(o->scheme));
}

}  // namespace

std::optional<HostPort> parse_host_header(std::string_view value) {
  const std::string v = lower(trim(value));
  if (v.empty()) return std::nullopt;
  HostPort out;
  std::string rest;
  if (v.front() == '[') {
    const auto close = v.find(']');
    if (close == std::string::npos) return std::nullopt;
    out.host = v.substr(1, close - 1);
    in6_addr a6{};
    if (inet_pton(AF_INET6, out.host.c_str(), &a6) != 1) return std::nullopt;
    rest = v.substr(close + 1);
    if (!rest.empty() && rest.front() != ':') return std::nullopt;
  } else {
    const auto colon = v.find(':');
    if (colon != std::string::npos && v.find(':', colon + 1) != std::string::npos) return std::nullopt;
    out.host = v.substr(0, colon);
    if (!plausible_name(out.host)) return std::nullopt;
    if (colon != std::string::npos) rest = v.substr(colon);
  }
  if (!rest.empty()) {
    out.port = parse_port(std::string_view(rest).substr(1));
    if (!out.port) return std::nullopt;
  }
  return out;
}

std::optional<Origin> parse_origin(std::string_view value) {
  const std::string v = lower(trim(value));
  const auto sep = v.find("://");
  if (sep == std::string::npos) return std::nullopt;
  Origin o;
  o.scheme = v.substr(0, sep);
  if (o.scheme != "http" && o.scheme != "https") return std::nullopt;
  const std::string authority = v.substr(sep + 3);
  if (authority.find_first_of("/?#@") != std::string::npos) return std::nullopt;
  auto h = parse_host_header(authority);
  if (!h) return std::nullopt;
  o.host = *h;
  return o;
}

bool is_loopback_host(const std::string& host) {
  const std::string h = strip_brackets(lower(host));
  if (h == "localhost" || h == "localhost.") return true;
  in_addr a4{};
  if (inet_pton(AF_INET, h.c_str(), &a4) == 1) return (ntohl(a4.s_addr) >> 24) == 127;
  in6_addr a6{};
  if (inet_pton(AF_INET6, h.c_str(), &a6) == 1) return std::memcmp(&a6, &in6addr_loopback, sizeof a6) == 0;
  return false;
}

std::optional<Response> refuse_cross_site(const Request& req, const EdgePolicy& policy) {
  const std::string raw_host = req.header("host");
  if (trim(raw_host).empty()) return problem_response(400, "Host required", "HTTP/1.1 requests carry a Host header");
  const auto host = parse_host_header(raw_host);
  if (!host) return problem_response(400, "Bad Host header", "'" + raw_host + "' is not a host[:port]");
  if (!host_allowed(host->host, policy)) {
    return problem_response(421, "Misdirected request",
                            "this daemon answers to 127.0.0.1, [::1] and localhost (and hosts given with "
                            "--allow-host), not '" + shown_host(*host) + "'",
                            "", {{"host", shown_host(*host)}});
  }
  const auto it = req.headers.find("origin");
  if (it != req.headers.end()) {
    if (origin_allowed(it->second, *host, policy)) return std::nullopt;
    return problem_response(403, "Cross-origin request refused",
                            "requests from pages of origin '" + it->second + "' are refused: only the daemon's own "
                            "origin (port " + std::to_string(policy.port) + ") and origins given with "
                            "--allow-origin may act on the rig",
                            "", {{"origin", it->second}});
  }
  // No Origin: a program, a navigation, or a page's <img>/<script> GET.
  // Browsers say which in the fetch metadata; only a navigation may come
  // from another site (a link to the dashboard), not a subresource that
  // would make the compute lane work for a page nobody asked.
  const std::string site = lower(req.header("sec-fetch-site"));
  const bool navigation =
      lower(req.header("sec-fetch-mode")) == "navigate" && (req.method == "GET" || req.method == "HEAD");
  if ((site == "cross-site" || site == "same-site") && !navigation)
    return problem_response(403, "Cross-site request refused",
                            "a " + site + " " + req.method + " that is not a navigation (Sec-Fetch-Site: " + site +
                                ") is refused",
                            "", {{"sec_fetch_site", site}});
  return std::nullopt;
}

}  // namespace amb::daemon
