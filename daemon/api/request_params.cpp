#include "daemon/api/request_params.hpp"

#include <sstream>
#include <stdexcept>

namespace amb::daemon {

using nlohmann::json;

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
