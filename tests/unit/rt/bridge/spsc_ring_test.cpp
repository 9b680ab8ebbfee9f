#include "rt/bridge/spsc_ring.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

#include "tests/support/counting_allocator.hpp"

namespace amb::bridge {
namespace {

// A payload whose fields are tied to each other, so a torn copy (half old, half
// new slot contents) is detected.
struct Sample {
  std::uint64_t seq;
  std::uint64_t check;  // = ~seq
  double value;         // = seq * 0.5
};

Sample make_sample(std::uint64_t seq) { return Sample{seq, ~seq, static_cast<double>(seq) * 0.5}; }

TEST(SpscRing, RejectsCapacityThatIsNotAPowerOfTwo) {
  EXPECT_THROW(SpscRing<int>(0), ConfigError);
  EXPECT_THROW(SpscRing<int>(1), ConfigError);
  EXPECT_THROW(SpscRing<int>(12), ConfigError);
  EXPECT_NO_THROW(SpscRing<int>(16));
}

TEST(SpscRing, FifoOrderFullDropsAndWrapAround) {
  SpscRing<Sample> ring(8);
  // Fill exactly to capacity: all accepted.
  for (std::uint64_t i = 0; i < 8; ++i) EXPECT_TRUE(ring.push(make_sample(i)));
  EXPECT_EQ(ring.size_approx(), 8u);
  EXPECT_EQ(ring.free_slots(), 0u);
  // Three more are dropped, not overwritten.
  for (std::uint64_t i = 8; i < 11; ++i) EXPECT_FALSE(ring.push(make_sample(i)));
  EXPECT_EQ(ring.pushed(), 8u);
  EXPECT_EQ(ring.dropped(), 3u);

  Sample s{};
  for (std::uint64_t i = 0; i < 8; ++i) {
    ASSERT_TRUE(ring.pop(s));
    EXPECT_EQ(s.seq, i);
  }
  EXPECT_FALSE(ring.pop(s));

  // Many laps around the storage, with pop_bulk of varying sizes.
  std::uint64_t next_push = 100, next_pop = 100;
  Sample out[5];
  for (int lap = 0; lap < 1000; ++lap) {
    const int n_push = 1 + lap % 8;
    for (int k = 0; k < n_push; ++k) ASSERT_TRUE(ring.push(make_sample(next_push++)));
    const std::size_t got = ring.pop_bulk(out, 5);
    for (std::size_t k = 0; k < got; ++k) ASSERT_EQ(out[k].seq, next_pop++);
    while (ring.pop(s)) ASSERT_EQ(s.seq, next_pop++);
  }
  EXPECT_EQ(next_pop, next_push);
  EXPECT_EQ(ring.dropped(), 3u);
}

TEST(SpscRing, PushAndPopDoNotAllocate) {
  ASSERT_TRUE(test::counting_allocator_installed());
  SpscRing<Sample> ring(1024);
  Sample s{};
  test::AllocationCounter counter;
  for (std::uint64_t i = 0; i < 100000; ++i) {
    ring.push(make_sample(i));
    if (i % 3 == 0) ring.pop(s);
  }
  EXPECT_EQ(counter.allocations(), 0u);
  EXPECT_EQ(counter.deallocations(), 0u);
}

// Producer pushes 0..N-1 as fast as it can; a slower consumer checks that the
// sequence numbers it receives are strictly increasing and untorn, and that the
// gaps it sees add up exactly to the producer's drop count.
TEST(SpscRing, TwoThreadsSequenceAndExactDropCount) {
  constexpr std::uint64_t kN = 2'000'000;
  SpscRing<Sample> ring(1024);
  std::atomic<bool> producer_done{false};
  std::uint64_t producer_failures = 0;

  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kN; ++i)
      if (!ring.push(make_sample(i))) ++producer_failures;
    producer_done.store(true, std::memory_order_release);
  });

  std::uint64_t received = 0, gaps = 0, torn = 0, out_of_order = 0;
  std::int64_t last = -1;
  Sample buf[64];
  std::uint64_t spins = 0;
  for (;;) {
    const bool done = producer_done.load(std::memory_order_acquire);
    const std::size_t n = ring.pop_bulk(buf, 1 + (spins++ % 64));  // vary the bulk size
    for (std::size_t k = 0; k < n; ++k) {
      const Sample& s = buf[k];
      if (s.check != ~s.seq || s.value != static_cast<double>(s.seq) * 0.5) ++torn;
      if (static_cast<std::int64_t>(s.seq) <= last) ++out_of_order;
      gaps += s.seq - static_cast<std::uint64_t>(last + 1);
      last = static_cast<std::int64_t>(s.seq);
      ++received;
    }
    if (done && n == 0 && ring.size_approx() == 0) break;
  }
  producer.join();
  gaps += kN - static_cast<std::uint64_t>(last + 1);  // trailing drops

  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(out_of_order, 0u);
  EXPECT_EQ(received + ring.dropped(), kN);
  EXPECT_EQ(ring.dropped(), producer_failures);
  EXPECT_EQ(gaps, ring.dropped());
  EXPECT_EQ(ring.pushed(), received);
  RecordProperty("dropped", static_cast<int>(ring.dropped()));
}

}  // namespace
}  // namespace amb::bridge
