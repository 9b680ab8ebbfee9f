#include "daemon/api/http_types.hpp"

#include <cctype>

#include "rt/core/error.hpp"
#include "app/codec/schema.hpp"

namespace amb::daemon {

using nlohmann::json;

json parse_request_json(std::string_view text) {
  try {
    return codec::parse_json(text);
  } catch (const json::exception& e) {
    throw ConfigError("", std::string("invalid JSON: ") + e.what());
  }
}

Response json_response(int status, const json& body) {
  Response r;
  r.status = status;
  // replace: an error detail may quote bytes of a request that are not UTF-8
  r.body = body.dump(-1, ' ', false, json::error_handler_t::replace);
  return r;
}

namespace {
const char* problem_slug(int status) {
  switch (status) {
    case 400: return "bad-request";
    case 401: return "unauthorized";
    case 403: return "forbidden";
    case 404: return "not-found";
    case 405: return "method-not-allowed";
    case 409: return "conflict";
    case 413: return "payload-too-large";
    case 414: return "uri-too-long";
    case 415: return "unsupported-media-type";
    case 421: return "misdirected-request";
    case 422: return "validation";
    case 426: return "upgrade-required";
    case 429: return "too-many-requests";
    case 431: return "request-header-fields-too-large";
    case 503: return "unavailable";
    default: return status >= 500 ? "internal" : "error";
  }
}
}  // namespace

Response problem_response(int status, const std::string& title, const std::string& detail,
                          const std::string& pointer, const json& extra) {
  json j = extra.is_object() ? extra : json::object();
  j["type"] = std::string("https://amb-rig.local/problems/") + problem_slug(status);
  j["title"] = title;
  j["status"] = status;
  j["detail"] = detail;
  if (!pointer.empty() || status == 422) j["pointer"] = pointer;
  Response r = json_response(status, j);
  r.content_type = "application/problem+json";
  return r;
}

bool is_json_media_type(std::string_view content_type) {
  std::string t(content_type.substr(0, content_type.find(';')));
  for (auto& c : t) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  while (!t.empty() && (t.back() == ' ' || t.back() == '\t')) t.pop_back();
  while (!t.empty() && (t.front() == ' ' || t.front() == '\t')) t.erase(0, 1);
  if (t == "application/json") return true;
  const std::string prefix = "application/", suffix = "+json";
  return t.size() > prefix.size() + suffix.size() && t.compare(0, prefix.size(), prefix) == 0 &&
         t.compare(t.size() - suffix.size(), suffix.size(), suffix) == 0 &&
         t.find('/', prefix.size()) == std::string::npos;
}

std::string url_decode(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (c == '+') {
      out += ' ';
    } else if (c == '%' && i + 2 < s.size() && std::isxdigit(static_cast<unsigned char>(s[i + 1])) &&
               std::isxdigit(static_cast<unsigned char>(s[i + 2]))) {
      out += static_cast<char>(std::stoi(s.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else {
      out += c;
    }
  }
  return out;
}

void split_target(const std::string& target, std::string& path, std::map<std::string, std::string>& query) {
  const auto q = target.find('?');
  path = url_decode(target.substr(0, q));
  query.clear();
  if (q == std::string::npos) return;
  const std::string qs = target.substr(q + 1);
  std::size_t start = 0;
  while (start <= qs.size()) {
    auto amp = qs.find('&', start);
    if (amp == std::string::npos) amp = qs.size();
    const std::string part = qs.substr(start, amp - start);
    if (!part.empty()) {
      const auto eq = part.find('=');
      if (eq == std::string::npos) query[url_decode(part)] = "";
      else query[url_decode(part.substr(0, eq))] = url_decode(part.substr(eq + 1));
    }
    start = amp + 1;
  }
}

}  // namespace amb::daemon
