// The daemon's own request and response: what a handler sees of HTTP.
//
// Handlers are pure functions `Response handle(const Request&, Services&)`
// (DESIGN.md section 4). They never see Beast: the network layer
// (daemon/net/http_server.cpp) copies the few fields below out of a Beast
// request and writes the Response back, so every handler and the whole router
// are unit-tested by building a Request by hand, with no socket.
//
// Errors inside handlers are thrown as ApiError and become RFC 9457
// problem+json in one place (the router), so a handler cannot forget the
// format; ConfigError from the numerical core (JSON pointer + message) maps
// to 422 with the pointer.
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <functional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace amb::daemon {

struct Request {
  std::string method;  ///< "GET", "POST", ...
  std::string target;  ///< path + query as received
  std::string path;    ///< decoded path without the query
  std::map<std::string, std::string> query;
  std::map<std::string, std::string> headers;  ///< lower-case names
  std::string body;
  std::string remote_address;  ///< the peer's IP address ("127.0.0.1"); empty when not from a socket

  [[nodiscard]] std::string header(const std::string& lower_name) const {
    auto it = headers.find(lower_name);
    return it == headers.end() ? std::string() : it->second;
  }
  [[nodiscard]] bool has_query(const std::string& k) const { return query.count(k) != 0; }
};

struct Response {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;  ///< extra headers (Location, Allow, ...)
  /// A response that is not ready yet: the server calls defer(complete) and
  /// sends what `complete` receives, whenever it is called, from whichever
  /// thread. The handler thread is free meanwhile (no sleeping, no polling).
  /// Used by controller activation, whose checks run on their own thread.
  std::function<void(std::function<void(Response)>)> defer;

  [[nodiscard]] std::string header(const std::string& name) const {
    for (const auto& [k, v] : headers)
      if (k == name) return v;
    return {};
  }
};

/// A handler's refusal: becomes a problem+json response.
class ApiError : public std::runtime_error {
 public:
  ApiError(int status, std::string title, const std::string& detail, std::string pointer = {},
           nlohmann::json extra = nlohmann::json::object())
      : std::runtime_error(detail), status_(status), title_(std::move(title)), pointer_(std::move(pointer)),
        extra_(std::move(extra)) {}
  [[nodiscard]] int status() const noexcept { return status_; }
  [[nodiscard]] const std::string& title() const noexcept { return title_; }
  [[nodiscard]] const std::string& pointer() const noexcept { return pointer_; }
  [[nodiscard]] const nlohmann::json& extra() const noexcept { return extra_; }

 private:
  int status_;
  std::string title_, pointer_;
  nlohmann::json extra_;
};

Response json_response(int status, const nlohmann::json& body);
/// RFC 9457: {type, title, status, detail, pointer?} plus `extra` members.
Response problem_response(int status, const std::string& title, const std::string& detail,
                          const std::string& pointer = {}, const nlohmann::json& extra = nlohmann::json::object());

/// codec::parse_json, plus the nlohmann errors it lets through (a number
/// literal out of double range, "1e999", is out_of_range 406) as
/// ConfigError: every bad body is the client's error, never a 500.
nlohmann::json parse_request_json(std::string_view text);

/// Content-Type names JSON: media type application/json or application/*+json
/// (parameters such as charset ignored, case-insensitive).
bool is_json_media_type(std::string_view content_type);

/// "a=1&b=x%20y" -> {a:1, b:"x y"}; path part of target split off.
void split_target(const std::string& target, std::string& path, std::map<std::string, std::string>& query);
std::string url_decode(const std::string& s);

}  // namespace amb::daemon
