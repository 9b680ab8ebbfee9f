#include "rt/loop/histogram.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "tests/support/counting_allocator.hpp"

namespace amb::loop {
namespace {

TEST(LatencyHistogram, BucketEdgesAreContiguousAndWithinRelativeWidth) {
  // Every value maps to a bucket whose upper edge is >= the value and whose
  // width is at most 1/16 of its lower edge (or 1 below 32).
  std::uint64_t prev_upper = 0;
  for (int b = 0; b < LatencyHistogram::kBuckets; ++b) {
    const std::uint64_t up = LatencyHistogram::bucket_upper(b);
    const std::uint64_t lo = b == 0 ? 0 : prev_upper + 1;
    ASSERT_EQ(LatencyHistogram::bucket_of(lo), b);
    ASSERT_EQ(LatencyHistogram::bucket_of(up), b);
    if (lo >= 32) {
      ASSERT_LE(static_cast<double>(up - lo + 1), static_cast<double>(lo) / 16.0 + 1e-9);
    }
    prev_upper = up;
  }
  EXPECT_EQ(prev_upper, ~std::uint64_t{0});  // the whole uint64 range is covered
  EXPECT_EQ(LatencyHistogram::bucket_of(31), 31);
  EXPECT_EQ(LatencyHistogram::bucket_of(32), 32);
  EXPECT_EQ(LatencyHistogram::bucket_of(33), 32);  // width 2 from 32 on
  EXPECT_EQ(LatencyHistogram::bucket_of(34), 33);
}

TEST(LatencyHistogram, ExactForSmallValues) {
  LatencyHistogram h;
  for (int v : {3, 1, 2, 2, 7}) h.record(v);
  EXPECT_EQ(h.count(), 5u);
  EXPECT_EQ(h.min(), 1u);
  EXPECT_EQ(h.max(), 7u);
  EXPECT_EQ(h.percentile(0.5), 2u);  // sorted 1 2 2 3 7, rank ceil(2.5) = 3 -> 2
  EXPECT_EQ(h.percentile(0.8), 3u);  // rank 4
  EXPECT_DOUBLE_EQ(h.mean(), 3.0);
  h.record(-5);  // clamps to 0
  EXPECT_EQ(h.min(), 0u);
}

// Against exact order statistics of a seeded log-normal sample (a latency-
// like shape spanning 100 ns .. 1 ms): each estimate must be >= the true
// value and at most 6.25 % above it (the bucket width bound of the header).
TEST(LatencyHistogram, PercentilesWithinBucketBoundOfExactOrderStatistics) {
  std::mt19937_64 rng(42);
  std::lognormal_distribution<double> dist(std::log(5000.0), 1.0);
  std::vector<std::int64_t> v(200000);
  for (auto& x : v) x = static_cast<std::int64_t>(dist(rng));
  LatencyHistogram h;
  for (auto x : v) h.record(x);
  std::sort(v.begin(), v.end());
  for (double q : {0.5, 0.9, 0.99, 0.999}) {
    const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
    const auto exact = static_cast<double>(v[rank - 1]);
    const auto est = static_cast<double>(h.percentile(q));
    EXPECT_GE(est, exact) << q;
    EXPECT_LE(est, exact * (1.0 + 1.0 / 16.0) + 1.0) << q;
  }
  EXPECT_EQ(h.max(), static_cast<std::uint64_t>(v.back()));
  EXPECT_EQ(h.percentile(1.0), h.max());
}

TEST(LatencyHistogram, RecordDoesNotAllocate) {
  ASSERT_TRUE(test::counting_allocator_installed());
  LatencyHistogram h;
  test::AllocationCounter counter;
  for (std::int64_t i = 0; i < 100000; ++i) h.record(i * 37 % 100003);
  (void)h.percentile(0.99);
  EXPECT_EQ(counter.allocations(), 0u);
}

}  // namespace
}  // namespace amb::loop
