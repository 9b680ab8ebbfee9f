// libFuzzer target: the pure request path of ambd up to the handlers. The
// first input byte picks a route's body schema, the rest is the body (and,
// split at the first newline, a request target for the query parser, and
// Host / Origin / Content-Type values for the edge policy): target parsing,
// Host and Origin parsing, JSON parsing, schema validation (valijson, the embedded
// schemas), the rig speed limit walk, and the CSV flattener on whatever
// parsed. Any exception other than amb::ConfigError is a finding, as are
// ASan reports.
#include <cstddef>
#include <cstdint>
#include <map>
#include <string>

#include "daemon/api/csv.hpp"
#include "daemon/api/edge_policy.hpp"
#include "daemon/api/http_types.hpp"
#include "daemon/api/limits.hpp"
#include "rt/core/error.hpp"
#include "app/codec/schema.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  static const char* const kSchemas[] = {"api_rig_command", "api_model_create", "api_run_start", "api_record_request",
                                         "api_ws_client_message", "controller", "rig_request", "design_request",
                                         "api_config"};
  const char* schema = kSchemas[data[0] % (sizeof kSchemas / sizeof kSchemas[0])];
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  const auto nl = text.find('\n');
  if (nl != std::string::npos) {
    std::string path;
    std::map<std::string, std::string> query;
    amb::daemon::split_target(text.substr(0, nl), path, query);
    // The same line as the headers a browser controls: Host, Origin, Content-Type.
    amb::daemon::Request r;
    r.headers["host"] = text.substr(0, nl);
    const auto sp = r.headers["host"].find(' ');
    if (sp != std::string::npos) r.headers["origin"] = r.headers["host"].substr(sp + 1);
    amb::daemon::EdgePolicy policy;
    policy.port = 8080;
    policy.allowed_hosts = {"rig.lab.example"};
    policy.allowed_origins = {"https://dash.lab.example"};
    (void)amb::daemon::refuse_cross_site(r, policy);
    (void)amb::daemon::is_json_media_type(text.substr(0, nl));
  }
  try {
    const nlohmann::json body =
        amb::daemon::parse_request_json(nl == std::string::npos ? text : text.substr(nl + 1));
    (void)amb::daemon::result_to_csv(body);
    amb::daemon::check_speed_limits(body, "");
    amb::codec::validate_schema(schema, body);
  } catch (const amb::ConfigError& e) {
    (void)amb::daemon::problem_response(422, "Invalid request", e.detail(), e.field());
  }
  return 0;
}
