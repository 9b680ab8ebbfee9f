// The REST API as data: a route table of (method, path pattern, role,
// handler, lane), matched by path segments, plus the cross-cutting concerns
// every route shares, applied once here rather than in each handler:
//  - authentication and roles (viewer reads, operator acts; 401 / 403;
//    failed tokens throttled, 429: daemon/api/token_guard.hpp),
//  - body size limit (413), content type (415: every POST, with a body or
//    not, says application/json, which a cross-site no-cors request cannot),
//    JSON syntax (400),
//  - Idempotency-Key on POST (same key + same body -> the stored first
//    response; same key + other body -> 422),
//  - exceptions -> RFC 9457 problem+json (ApiError as thrown, ConfigError
//    -> 422 with its JSON pointer, storage failure -> 503).
// Handlers stay pure: Request in, Response out, Services for state. The
// route table is also what the OpenAPI consistency test compares against
// schema/openapi.json.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "daemon/api/http_types.hpp"
#include "daemon/rig/activation_service.hpp"
#include "daemon/rig/event_log.hpp"
#include "daemon/api/token_guard.hpp"
#include "daemon/rig/live_rig.hpp"
#include "daemon/runs/run_manager.hpp"
#include "daemon/storage/store.hpp"
#include "daemon/stream/hub.hpp"

namespace amb::daemon {

enum class Role { kNone = 0, kViewer = 1, kOperator = 2 };
const char* to_string(Role r);

struct ServiceOptions {
  bool auth_required = false;
  std::string web_dir;                       ///< static files; empty: none
  std::size_t body_limit = 4u * 1024 * 1024;  ///< bytes
  std::string version = AMB_VERSION;
};

struct Services {
  Store& store;
  RunManager& runs;
  LiveRig& rig;
  StreamHub& hub;
  ServiceOptions options;
  EventLog* events = nullptr;                ///< the rig's event log (GET /events)
  ActivationService* activation = nullptr;   ///< controller swaps and the rig profile
  std::shared_ptr<TokenGuard> token_guard = std::make_shared<TokenGuard>();
};

using PathParams = std::map<std::string, std::string>;
using Handler = std::function<Response(const Request&, Services&, const PathParams&)>;

/// Which handler pool of the HTTP server answers a route (DESIGN.md section
/// 8, control before computation): the control lane (rig commands and state,
/// controller swaps, health, small reads) never waits behind the compute lane
/// (modes, Campbell, model and controller creation, run starts, big results),
/// which is bounded and sheds load with 503 + Retry-After. kInline routes are
/// answered on the io thread that read them, with no hop to a lane and back:
/// only reads of in-memory state that take no lock held across I/O or
/// computation (health, whoami, the rig state, the OpenAPI text), so they
/// cost what the JSON costs.
enum class Lane { kControl, kCompute, kInline };

struct Route {
  std::string method;
  std::string pattern;  ///< "/api/v1/runs/{id}/abort"
  Role role;            ///< least role needed
  Handler handler;
  Lane lane = Lane::kControl;
};

class Router {
 public:
  Router();
  Response handle(const Request& req, Services& s) const;
  [[nodiscard]] const std::vector<Route>& routes() const noexcept { return routes_; }
  /// The lane of the route `req` goes to (control for static files and for
  /// requests no route takes: their 404 / 405 is quick).
  [[nodiscard]] Lane lane(const Request& req) const;

  /// The caller's role; nullopt + `error` filled when the request must be
  /// refused (401; 429 while the client address is throttled after failed
  /// tokens). Without --auth everyone is operator. Tokens come from the
  /// Authorization header only; `allow_query_token` also takes
  /// ?access_token= (the WebSocket upgrade: browsers cannot set headers
  /// there). Defined in daemon/api/token_routes.cpp.
  static std::optional<Role> authenticate(const Request& req, Services& s, Response& error,
                                          bool allow_query_token = false);

 private:
  Response dispatch(const Request& req, Services& s) const;
  const Route* find_route(const Request& req, PathParams& params, std::string& allow) const;
  std::vector<Route> routes_;
};

/// Matches "/api/v1/runs/12" against "/api/v1/runs/{id}".
bool match_pattern(const std::string& pattern, const std::string& path, PathParams& params);

}  // namespace amb::daemon
