#include "daemon/stream/ws_protocol.hpp"

#include "daemon/api/http_types.hpp"
#include "rt/core/error.hpp"
#include "app/codec/schema.hpp"

namespace amb::daemon {

using nlohmann::json;

ClientMessage parse_client_message(std::string_view text) noexcept {
  ClientMessage m;
  try {
    const json j = parse_request_json(text);
    codec::validate_schema("api_ws_client_message", j);
    const std::string type = j.at("type").get<std::string>();
    if (type == "subscribe") {
      m.type = ClientMessage::Type::kSubscribe;
      m.telemetry_hz = j.value("telemetry_hz", 30.0);
      m.events = j.value("events", true);
    } else if (type == "unsubscribe") {
      m.type = ClientMessage::Type::kUnsubscribe;
    } else {
      m.type = ClientMessage::Type::kPing;
    }
  } catch (const ConfigError& e) {
    m.type = ClientMessage::Type::kInvalid;
    m.detail = e.field().empty() ? e.detail() : e.field() + ": " + e.detail();
  } catch (const std::exception& e) {
    m.type = ClientMessage::Type::kInvalid;
    m.detail = e.what();
  }
  return m;
}

bool WriteQueue::push_telemetry(std::string frame) {
  if (telemetry_ >= telemetry_limit_) {
    ++dropped_;
    return false;
  }
  q_.push_back({std::move(frame), true});
  ++telemetry_;
  return true;
}

void WriteQueue::push_event(std::string frame) {
  q_.push_back({std::move(frame), false});
  ++events_;
}

void WriteQueue::pop() {
  if (q_.front().telemetry) --telemetry_;
  else --events_;
  q_.pop_front();
}

}  // namespace amb::daemon
