// libFuzzer target: WebSocket client messages. parse_client_message must
// never throw and must classify every input; the session's bounded write
// queue is driven by the parsed messages to check its invariants (telemetry
// bounded, events kept, counts consistent).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "daemon/stream/ws_protocol.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using amb::daemon::ClientMessage;
  const std::string text(reinterpret_cast<const char*>(data), size);
  amb::daemon::WriteQueue q(4, 64);
  std::size_t events = 0;
  // Several messages per input, split at NUL bytes, as a session reads them.
  std::size_t start = 0;
  while (start <= text.size()) {
    auto end = text.find('\0', start);
    if (end == std::string::npos) end = text.size();
    const ClientMessage m = amb::daemon::parse_client_message(std::string_view(text).substr(start, end - start));
    switch (m.type) {
      case ClientMessage::Type::kSubscribe:
        if (!(m.telemetry_hz >= 0 && m.telemetry_hz <= amb::daemon::kMaxTelemetryHz)) std::abort();
        for (int i = 0; i < 6; ++i) q.push_telemetry("t");
        break;
      case ClientMessage::Type::kInvalid:
        if (m.detail.empty()) std::abort();
        q.push_event("error");
        ++events;
        break;
      default:
        q.push_event("pong");
        ++events;
    }
    if (q.size() < events) std::abort();  // an event was lost
    start = end + 1;
  }
  while (!q.empty()) q.pop();
  return 0;
}
