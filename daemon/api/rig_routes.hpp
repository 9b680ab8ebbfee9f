// The rig's routes: its state and commands, its profile (which rig the
// checks judge), the event log, and controller activation with its deferred
// answer. Commands that move the rotor run on the control lane; an
// activation's checks run on the activation service's thread
// (daemon/rig/activation_service.hpp), never on a handler thread.
#pragma once

#include <map>
#include <string>

#include "daemon/api/http_types.hpp"

namespace amb::daemon {

struct Services;
using RouteParams = std::map<std::string, std::string>;

/// GET /api/v1/rig: lifecycle, speed, controller, alarm, RT statistics.
Response rig_state(const Request& req, Services& s, const RouteParams& params);
/// POST /api/v1/rig/commands: levitate, speed, clear_fault (409 while a run owns the rig); stop and
/// emergency_stop always (they abort the owning run).
Response rig_command(const Request& req, Services& s, const RouteParams& params);
/// GET /api/v1/rig/profile, PUT /api/v1/rig/profile ({profile} | {validation_run_id} | {reset}).
Response rig_profile(const Request& req, Services& s, const RouteParams& params);
Response set_rig_profile(const Request& req, Services& s, const RouteParams& params);
/// GET /api/v1/events?severity=&limit=&cursor=: the rig event log, newest first.
Response list_events(const Request& req, Services& s, const RouteParams& params);
/// GET /api/v1/activations/{id}: one activation job and its checks.
Response get_activation(const Request& req, Services& s, const RouteParams& params);
/// POST /api/v1/controllers/{id}/activate {override?: {reason}}: deferred; 200 when the loop took the
/// controller, 409 with the reason, poles and channels when the checks refused it.
Response activate_controller(const Request& req, Services& s, const RouteParams& params);

}  // namespace amb::daemon
