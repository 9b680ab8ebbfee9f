// The failed-token throttle on its own clock.
#include "daemon/api/token_guard.hpp"

#include <gtest/gtest.h>

namespace amb::daemon {
namespace {

using namespace std::chrono_literals;
using Clock = TokenGuard::Clock;

TEST(TokenGuard, ThrottlesAnAddressAfterMaxFailuresInTheWindow) {
  TokenGuard g({3, 60s});
  const Clock::time_point t0{};
  EXPECT_EQ(g.retry_after_s("10.0.0.1", t0), 0);
  EXPECT_FALSE(g.record_failure("10.0.0.1", t0));
  EXPECT_FALSE(g.record_failure("10.0.0.1", t0 + 1s));
  EXPECT_EQ(g.retry_after_s("10.0.0.1", t0 + 1s), 0);
  EXPECT_TRUE(g.record_failure("10.0.0.1", t0 + 2s));  // the third starts the throttle
  EXPECT_EQ(g.retry_after_s("10.0.0.1", t0 + 2s), 58);  // until the first leaves the window
  EXPECT_EQ(g.retry_after_s("10.0.0.2", t0 + 2s), 0);   // per address
  EXPECT_EQ(g.retry_after_s("10.0.0.1", t0 + 59s + 500ms), 1);
  EXPECT_EQ(g.retry_after_s("10.0.0.1", t0 + 60s), 0);  // one more try...
  EXPECT_TRUE(g.record_failure("10.0.0.1", t0 + 60s));  // ...and it fails: throttled again
  EXPECT_EQ(g.retry_after_s("10.0.0.1", t0 + 60s), 1);  // until the second failure leaves (t0 + 61 s)
  EXPECT_EQ(g.retry_after_s("10.0.0.1", t0 + 200s), 0);
}

TEST(TokenGuard, RateOfAPersistentGuesserIsMaxFailuresPerWindow) {
  TokenGuard g({10, 60s});
  Clock::time_point t{};
  int tried = 0;
  // A guesser trying every millisecond for 10 minutes: only attempts the
  // guard lets through count.
  for (int ms = 0; ms < 600000; ++ms, t += 1ms) {
    if (g.retry_after_s("x", t) > 0) continue;
    ++tried;
    g.record_failure("x", t);
  }
  std::printf("guesser: %d attempts in 600 s at 1 kHz (throttle 10 per 60 s)\n", tried);
  EXPECT_LE(tried, 10 * 11);
  EXPECT_GE(tried, 10 * 10);
}

TEST(TokenGuard, RemembersABoundedNumberOfAddresses) {
  TokenGuardOptions o;
  o.max_failures = 2;
  o.window = 1000s;  // nothing expires in this test: only the bound forgets
  o.max_clients = 4;
  TokenGuard g(o);
  const Clock::time_point t0{};
  g.record_failure("a", t0);
  g.record_failure("a", t0);
  ASSERT_GT(g.retry_after_s("a", t0), 0);
  for (int i = 0; i < 100; ++i) g.record_failure("spoof" + std::to_string(i), t0 + std::chrono::seconds(i));
  // "a" (the oldest) was forgotten to keep the map bounded; nothing grew without end.
  EXPECT_EQ(g.retry_after_s("a", t0 + 100s), 0);
}

TEST(TokenGuard, TouchIsDueOncePerInterval) {
  TokenGuard g({10, 60s, 4096, 60s});
  const Clock::time_point t0{};
  EXPECT_TRUE(g.touch_due(7, t0));
  EXPECT_FALSE(g.touch_due(7, t0 + 59s));
  EXPECT_TRUE(g.touch_due(8, t0 + 59s));
  EXPECT_TRUE(g.touch_due(7, t0 + 61s));
}

}  // namespace
}  // namespace amb::daemon
