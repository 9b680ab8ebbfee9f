#include "daemon/api/limits.hpp"

#include "rt/core/error.hpp"

namespace amb::daemon {

namespace {
std::string escape_pointer_token(const std::string& k) {
  std::string out;
  for (char c : k) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return out;
}
}  // namespace

void check_speed_limits(const nlohmann::json& doc, const std::string& pointer, double limit_rpm) {
  if (doc.is_object()) {
    for (const auto& [k, v] : doc.items()) {
      const std::string p = pointer + "/" + escape_pointer_token(k);
      if (v.is_number() && k.size() >= 4 && k.compare(k.size() - 4, 4, "_rpm") == 0 && v.get<double>() > limit_rpm)
        throw ConfigError(p, "above the rig's speed limit of " + std::to_string(static_cast<int>(limit_rpm)) + " rpm");
      check_speed_limits(v, p, limit_rpm);
    }
  } else if (doc.is_array()) {
    for (std::size_t i = 0; i < doc.size(); ++i) check_speed_limits(doc[i], pointer + "/" + std::to_string(i), limit_rpm);
  }
}

}  // namespace amb::daemon
