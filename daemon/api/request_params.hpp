// Query and path parameters shared by the route handlers: ids, bounded
// numbers (400 problem naming the parameter and its range), cursor pages.
#pragma once

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "daemon/api/http_types.hpp"
#include "daemon/storage/store.hpp"

namespace amb::daemon {

/// A path id ("12"); 404 problem when it is not one.
std::int64_t id_param(const std::map<std::string, std::string>& p, const char* name = "id");
/// ?k= as a number in [lo, hi], `def` when absent; 400 problem {parameter, minimum, maximum} otherwise.
double number_query(const Request& r, const std::string& k, double def, double lo, double hi);
/// ?k= as one of `allowed`, `def` when absent; 400 problem {parameter, allowed} otherwise.
std::string choice_query(const Request& r, const std::string& k, const std::string& def,
                         const std::vector<std::string>& allowed);
/// ?limit= (default 50, 1..500).
int limit_query(const Request& r);
/// ?cursor= as handed out in next_cursor.
std::optional<std::int64_t> cursor_query(const Request& r);
/// {items, next_cursor} with the cursor as an opaque string.
nlohmann::json page_json(const Page& p);

struct Services;
/// The request's JSON body: 400 when empty or malformed.
nlohmann::json parse_body(const Request& req);
/// The stored model / controller / run, or 404.
nlohmann::json get_model_or_404(Services& s, std::int64_t id);
nlohmann::json get_controller_or_404(Services& s, std::int64_t id);
nlohmann::json get_run_or_404(Services& s, std::int64_t id);
/// 409 while a rig-time run owns the live rig.
void refuse_if_rig_owned(Services& s);

}  // namespace amb::daemon
