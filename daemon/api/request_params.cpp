#include "daemon/api/request_params.hpp"

#include "daemon/api/router.hpp"
#include "daemon/api/limits.hpp"

#include <sstream>
#include <stdexcept>

namespace amb::daemon {

using nlohmann::json;

json parse_body(const Request& req) {
  if (req.body.empty()) throw ApiError(400, "Empty body", "a JSON body is required");
  try {
    return parse_request_json(req.body);
  } catch (const ConfigError& e) {
    throw ApiError(400, "Malformed JSON", e.detail());
  }
}

json get_model_or_404(Services& s, std::int64_t id) {
  auto m = s.store.model(id);
  if (!m) throw ApiError(404, "Not found", "no model " + std::to_string(id));
  return *m;
}

json get_controller_or_404(Services& s, std::int64_t id) {
  auto c = s.store.controller(id);
  if (!c) throw ApiError(404, "Not found", "no controller " + std::to_string(id));
  return *c;
}

json get_run_or_404(Services& s, std::int64_t id) {
  auto r = s.store.run(id);
  if (!r) throw ApiError(404, "Not found", "no run " + std::to_string(id));
  return *r;
}

void refuse_if_rig_owned(Services& s) {
  if (auto id = s.runs.rig_run())
    throw ApiError(409, "Rig busy", "rig-time run " + std::to_string(*id) + " owns the rig", "", {{"run_id", *id}});
}


std::int64_t id_param(const std::map<std::string, std::string>& p, const char* name) {
  const std::string& v = p.at(name);
  if (v.empty() || v.size() > 18 || v.find_first_not_of("0123456789") != std::string::npos)
    throw ApiError(404, "Not found", std::string("'") + v + "' is not an id");
  return std::stoll(v);
}

double number_query(const Request& r, const std::string& k, double def, double lo, double hi) {
  auto it = r.query.find(k);
  if (it == r.query.end() || it->second.empty()) return def;
  try {
    std::size_t used = 0;
    const double v = std::stod(it->second, &used);
    if (used != it->second.size() || !(v >= lo && v <= hi)) throw std::out_of_range(k);
    return v;
  } catch (const std::exception&) {
    std::ostringstream os;
    os << "query parameter " << k << " must be a number in [" << lo << ", " << hi << "]";
    throw ApiError(400, "Bad query parameter", os.str(), "", {{"parameter", k}, {"minimum", lo}, {"maximum", hi}});
  }
}

std::string choice_query(const Request& r, const std::string& k, const std::string& def,
                         const std::vector<std::string>& allowed) {
  auto it = r.query.find(k);
  if (it == r.query.end() || it->second.empty()) return def;
  for (const auto& a : allowed)
    if (a == it->second) return a;
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
  throw ApiError(400, "Bad query parameter", "query parameter " + k + " must be one of " + list, "",
                 {{"parameter", k}, {"allowed", allowed}});
}

int limit_query(const Request& r) { return static_cast<int>(number_query(r, "limit", 50, 1, 500)); }

std::optional<std::int64_t> cursor_query(const Request& r) {
  auto it = r.query.find("cursor");
  if (it == r.query.end() || it->second.empty()) return std::nullopt;
  if (it->second.size() > 18 || it->second.find_first_not_of("0123456789") != std::string::npos)
    throw ApiError(400, "Bad cursor", "cursor is not one this server handed out", "", {{"parameter", "cursor"}});
  return std::stoll(it->second);
}

json page_json(const Page& p) {
  return {{"items", p.items}, {"next_cursor", p.next_cursor ? json(std::to_string(*p.next_cursor)) : json(nullptr)}};
}

}  // namespace amb::daemon
