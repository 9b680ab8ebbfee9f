// The browser guards at the edge: Host (DNS rebinding, 421) and Origin
// (cross-site requests, 403), as pure functions of a hand-built request.
#include "daemon/api/edge_policy.hpp"

#include <gtest/gtest.h>

namespace amb::daemon {
namespace {

using nlohmann::json;

Request with_headers(std::map<std::string, std::string> headers) {
  Request r;
  r.method = "POST";
  r.target = r.path = "/api/v1/rig/commands";
  r.headers = std::move(headers);
  return r;
}

EdgePolicy policy_on(std::uint16_t port) {
  EdgePolicy p;
  p.port = port;
  return p;
}

int status_of(const Request& r, const EdgePolicy& p) {
  const auto refusal = refuse_cross_site(r, p);
  return refusal ? refusal->status : 0;
}

TEST(EdgePolicy, ParsesHostHeaders) {
  auto h = parse_host_header("127.0.0.1:8080");
  ASSERT_TRUE(h);
  EXPECT_EQ(h->host, "127.0.0.1");
  EXPECT_EQ(h->port, 8080);
  h = parse_host_header("[::1]:9");
  ASSERT_TRUE(h);
  EXPECT_EQ(h->host, "::1");
  EXPECT_EQ(h->port, 9);
  h = parse_host_header(" LocalHost ");
  ASSERT_TRUE(h);
  EXPECT_EQ(h->host, "localhost");
  EXPECT_FALSE(h->port);
  for (const char* bad : {"", "::1", "[::1", "[zz]:1", "a b", "host:", "host:0", "host:70000", "host:8x", "a/b", "a@b"})
    EXPECT_FALSE(parse_host_header(bad)) << bad;
}

TEST(EdgePolicy, LoopbackNames) {
  for (const char* h : {"localhost", "127.0.0.1", "127.1.2.3", "::1", "[::1]", "0:0:0:0:0:0:0:1", "LOCALHOST"})
    EXPECT_TRUE(is_loopback_host(h)) << h;
  for (const char* h : {"evil.example", "128.0.0.1", "10.0.0.1", "::2", "localhost.evil.example", "127.0.0.1.nip.io"})
    EXPECT_FALSE(is_loopback_host(h)) << h;
}

TEST(EdgePolicy, ParsesOrigins) {
  auto o = parse_origin("http://localhost:3000");
  ASSERT_TRUE(o);
  EXPECT_EQ(o->scheme, "http");
  EXPECT_EQ(o->host.host, "localhost");
  EXPECT_EQ(o->host.port, 3000);
  for (const char* bad : {"null", "file://", "ftp://localhost", "http://localhost/x", "http://u@localhost",
                          "http://127.0.0.1:8080.evil.example", "localhost:8080"})
    EXPECT_FALSE(parse_origin(bad)) << bad;
}

TEST(EdgePolicy, HostMustBeLoopbackOrAllowed) {
  const EdgePolicy p = policy_on(8080);
  for (const char* ok : {"127.0.0.1:8080", "127.0.0.1", "localhost:8080", "[::1]:8080", "localhost"})
    EXPECT_EQ(status_of(with_headers({{"host", ok}}), p), 0) << ok;
  const auto evil = refuse_cross_site(with_headers({{"host", "evil.example"}}), p);
  ASSERT_TRUE(evil);
  EXPECT_EQ(evil->status, 421);
  EXPECT_EQ(evil->content_type, "application/problem+json");
  EXPECT_EQ(json::parse(evil->body).at("host"), "evil.example");
  EXPECT_EQ(status_of(with_headers({{"host", "evil.example:8080"}}), p), 421);
  EXPECT_EQ(status_of(with_headers({}), p), 400);
  EXPECT_EQ(status_of(with_headers({{"host", "a b"}}), p), 400);
  EdgePolicy lab = p;
  lab.allowed_hosts = {"Rig.Lab.Example", "[fd00::5]"};
  EXPECT_EQ(status_of(with_headers({{"host", "rig.lab.example:8080"}}), lab), 0);
  EXPECT_EQ(status_of(with_headers({{"host", "[fd00::5]:8080"}}), lab), 0);
  EXPECT_EQ(status_of(with_headers({{"host", "evil.example"}}), lab), 421);
}

TEST(EdgePolicy, OriginMustBeTheDaemonsOwnOrConfigured) {
  const EdgePolicy p = policy_on(8080);
  auto req = [](const char* origin) { return with_headers({{"host", "127.0.0.1:8080"}, {"origin", origin}}); };
  // The dashboard the daemon serves, under every loopback name.
  for (const char* ok : {"http://127.0.0.1:8080", "http://localhost:8080", "http://[::1]:8080", "HTTP://LOCALHOST:8080"})
    EXPECT_EQ(status_of(req(ok), p), 0) << ok;
  // Another local page, any other site, sandboxed pages and files.
  for (const char* bad : {"http://localhost:3000", "http://127.0.0.1:3000", "https://evil.example", "null",
                          "http://evil.example:8080", "file://", "http://127.0.0.1"}) {
    const auto refusal = refuse_cross_site(req(bad), p);
    ASSERT_TRUE(refusal) << bad;
    EXPECT_EQ(refusal->status, 403) << bad;
    EXPECT_EQ(json::parse(refusal->body).at("origin"), bad);
  }
  // Configured origins match exactly (scheme, host and port; case and a trailing slash aside).
  EdgePolicy dash = p;
  dash.allowed_origins = {"https://dash.lab.example:8443/"};
  EXPECT_EQ(status_of(req("https://dash.lab.example:8443"), dash), 0);
  EXPECT_EQ(status_of(req("http://dash.lab.example:8443"), dash), 403);
  // An allowed host on the daemon's port is the daemon's own origin too.
  EdgePolicy lab = p;
  lab.allowed_hosts = {"rig.lab.example"};
  EXPECT_EQ(status_of(with_headers({{"host", "rig.lab.example:8080"}, {"origin", "http://rig.lab.example:8080"}}), lab), 0);
  EXPECT_EQ(status_of(with_headers({{"host", "rig.lab.example:8080"}, {"origin", "http://rig.lab.example:9"}}), lab), 403);
}

TEST(EdgePolicy, SameOriginThroughAMappedPortPasses) {
  // A container maps host port 18080 to the daemon's 8080: the page came
  // from the Host it sends to, so it is the daemon's own page.
  const EdgePolicy p = policy_on(8080);
  EXPECT_EQ(status_of(with_headers({{"host", "localhost:18080"}, {"origin", "http://localhost:18080"}}), p), 0);
  // Another port of the same host is not.
  EXPECT_EQ(status_of(with_headers({{"host", "localhost:18080"}, {"origin", "http://localhost:3000"}}), p), 403);
}

TEST(EdgePolicy, RequestsWithoutOriginPass) {
  // curl, Python, the lab script: no page, no Origin.
  EXPECT_EQ(status_of(with_headers({{"host", "127.0.0.1:8080"}}), policy_on(8080)), 0);
}

TEST(EdgePolicy, CrossSiteSubresourcesAreRefusedNavigationsPass) {
  const EdgePolicy p = policy_on(8080);
  auto get = [](std::map<std::string, std::string> h) {
    h["host"] = "127.0.0.1:8080";
    Request r = with_headers(std::move(h));
    r.method = "GET";
    r.path = "/api/v1/models/1/campbell";
    return r;
  };
  // <img src=".../campbell?points=400"> on another site: no Origin, but the fetch metadata says so.
  EXPECT_EQ(status_of(get({{"sec-fetch-site", "cross-site"}, {"sec-fetch-mode", "no-cors"}}), p), 403);
  EXPECT_EQ(status_of(get({{"sec-fetch-site", "same-site"}, {"sec-fetch-mode", "no-cors"}}), p), 403);
  // A link to the dashboard followed from another site, the dashboard's own requests, a typed URL.
  EXPECT_EQ(status_of(get({{"sec-fetch-site", "cross-site"}, {"sec-fetch-mode", "navigate"}}), p), 0);
  EXPECT_EQ(status_of(get({{"sec-fetch-site", "same-origin"}, {"sec-fetch-mode", "cors"}}), p), 0);
  EXPECT_EQ(status_of(get({{"sec-fetch-site", "none"}, {"sec-fetch-mode", "navigate"}}), p), 0);
  // A configured origin's CORS request is cross-site too, and carries its Origin: it passes.
  EdgePolicy dash = p;
  dash.allowed_origins = {"https://dash.lab.example"};
  EXPECT_EQ(status_of(get({{"sec-fetch-site", "cross-site"}, {"sec-fetch-mode", "cors"},
                           {"origin", "https://dash.lab.example"}}),
                      dash),
            0);
  // A cross-site POST navigation (a form) has an Origin and is judged by it.
  Request form = get({{"sec-fetch-site", "cross-site"}, {"sec-fetch-mode", "navigate"}, {"origin", "http://localhost:3000"}});
  form.method = "POST";
  EXPECT_EQ(status_of(form, p), 403);
}

}  // namespace
}  // namespace amb::daemon
