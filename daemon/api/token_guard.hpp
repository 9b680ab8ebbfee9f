// What happens to wrong bearer tokens: throttled per client address, logged,
// audited. A token is 256 random bits, so guessing one is hopeless; the point
// is that a guesser is seen (a stderr line and a token_audit row per failed
// attempt) and slowed to a crawl (after `max_failures` failures inside
// `window`, the address gets 429 + Retry-After until the oldest of them
// leaves the window: about max_failures per window, not 5,000 per second).
//
// The throttle refuses; it never sleeps. A handler thread held in a sleep is
// one the next request waits for, and the control lane must not wait.
// While an address is throttled, a correct token from it is refused too:
// letting it through would tell the guesser which guess was right. On
// loopback every client shares 127.0.0.1, so a local guesser locks local
// clients out for up to one window; that is the price, and it is short.
//
// It also decides when a successful use is written to tokens.last_used_at:
// at most once per `touch_interval` per token, so authenticated traffic does
// not become one database write per request.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <string>

namespace amb::daemon {

struct TokenGuardOptions {
  int max_failures = 10;
  std::chrono::seconds window{60};
  std::size_t max_clients = 4096;  ///< addresses remembered at once (the oldest are forgotten first)
  std::chrono::seconds touch_interval{60};
};

class TokenGuard {
 public:
  using Clock = std::chrono::steady_clock;
  explicit TokenGuard(TokenGuardOptions options = {}) : options_(options) {}

  [[nodiscard]] const TokenGuardOptions& options() const noexcept { return options_; }
  /// Seconds until `client` may present a token again (>= 1), 0 when it may now.
  int retry_after_s(const std::string& client, Clock::time_point now = Clock::now());
  /// Records one failed attempt; true when it is the one that starts a throttle.
  bool record_failure(const std::string& client, Clock::time_point now = Clock::now());
  /// True when a successful use of token `id` should be written now.
  bool touch_due(std::int64_t id, Clock::time_point now = Clock::now());

 private:
  void forget_old_locked(Clock::time_point now);

  TokenGuardOptions options_;
  std::mutex mutex_;
  std::map<std::string, std::deque<Clock::time_point>> failures_;  ///< per address, oldest first, <= max_failures
  std::map<std::int64_t, Clock::time_point> touched_;
};

}  // namespace amb::daemon
