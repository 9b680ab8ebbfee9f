#include "rt/bridge/triple_buffer.hpp"

#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <thread>

#include "tests/support/counting_allocator.hpp"

namespace amb::bridge {
namespace {

// A parameter set large enough to span several cache lines: a torn read would
// show up as words that disagree with each other.
struct ParamSet {
  std::uint64_t seq = 0;
  std::array<std::uint64_t, 31> words{};
};

ParamSet make_params(std::uint64_t seq) {
  ParamSet p;
  p.seq = seq;
  for (std::size_t i = 0; i < p.words.size(); ++i) p.words[i] = seq * 31 + i;
  return p;
}

bool consistent(const ParamSet& p) {
  for (std::size_t i = 0; i < p.words.size(); ++i)
    if (p.words[i] != p.seq * 31 + i) return false;
  return true;
}

TEST(TripleBuffer, InitialValueAndNothingNewBeforePublish) {
  TripleBuffer<int> tb(7);
  EXPECT_FALSE(tb.take());
  EXPECT_EQ(tb.front(), 7);
}

TEST(TripleBuffer, NewestWinsAndSupersededValueComesBack) {
  TripleBuffer<int> tb(0);
  EXPECT_FALSE(tb.write(1));  // nothing was pending
  EXPECT_TRUE(tb.has_new());
  EXPECT_TRUE(tb.write(2));   // 1 was never taken: superseded ...
  EXPECT_EQ(tb.back(), 1);    // ... and handed back to the writer
  EXPECT_TRUE(tb.write(3));
  EXPECT_EQ(tb.back(), 2);
  ASSERT_TRUE(tb.take());
  EXPECT_EQ(tb.front(), 3);
  EXPECT_FALSE(tb.take());    // no second take of the same publication
  EXPECT_EQ(tb.front(), 3);   // front stays stable
  EXPECT_FALSE(tb.write(4));  // 3 was taken: the back slot is stale, not superseded
  ASSERT_TRUE(tb.take());
  EXPECT_EQ(tb.front(), 4);
}

TEST(TripleBuffer, WriteAndTakeDoNotAllocate) {
  ASSERT_TRUE(test::counting_allocator_installed());
  TripleBuffer<ParamSet> tb;
  test::AllocationCounter counter;
  for (std::uint64_t i = 1; i <= 100000; ++i) {
    tb.back().seq = i;
    tb.publish();
    if (i % 2 == 0) tb.take();
  }
  EXPECT_EQ(counter.allocations(), 0u);
  EXPECT_EQ(tb.front().seq, 100000u);
}

// Writer publishes 1..N while the reader takes concurrently: every value the
// reader sees is untorn, strictly newer than the previous one, and after the
// writer finishes the reader's last take yields N (newest wins, nothing stale).
TEST(TripleBuffer, NewestWinsUnderConcurrency) {
  constexpr std::uint64_t kN = 500'000;
  TripleBuffer<ParamSet> tb;
  std::atomic<bool> writer_done{false};
  std::uint64_t superseded = 0;

  std::thread writer([&] {
    for (std::uint64_t i = 1; i <= kN; ++i) {
      tb.back() = make_params(i);
      if (tb.publish()) ++superseded;
    }
    writer_done.store(true, std::memory_order_release);
  });

  std::uint64_t last = 0, takes = 0, torn = 0, not_newer = 0;
  for (;;) {
    const bool done = writer_done.load(std::memory_order_acquire);
    if (tb.take()) {
      const ParamSet& p = tb.front();
      if (!consistent(p)) ++torn;
      if (p.seq <= last) ++not_newer;
      last = p.seq;
      ++takes;
    } else if (done) {
      break;
    }
  }
  writer.join();
  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(not_newer, 0u);
  EXPECT_EQ(last, kN);
  // Each publication is either taken or superseded, except that the last one
  // was taken: takes + superseded == N exactly.
  EXPECT_EQ(takes + superseded, kN);
}

}  // namespace
}  // namespace amb::bridge
