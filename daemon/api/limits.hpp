// Limits the daemon enforces on top of the request schemas: the rig's speed
// limit on any rig-time request (schemas of campaign kinds are written for
// analysis and the CLI, where a Campbell diagram may well go to 12000 rpm;
// what the rig may be told to spin at is the daemon's business).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace amb::daemon {

constexpr double kRigSpeedLimitRpm = 10000.0;

/// Any number under a key ending in "_rpm" above `limit_rpm`, anywhere in
/// `doc` -> ConfigError with its JSON pointer (prefixed by `pointer`).
void check_speed_limits(const nlohmann::json& doc, const std::string& pointer, double limit_rpm = kRigSpeedLimitRpm);

}  // namespace amb::daemon
