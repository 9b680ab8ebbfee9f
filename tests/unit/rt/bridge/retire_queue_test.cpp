#include "rt/bridge/retire_queue.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

#include "tests/support/counting_allocator.hpp"

namespace amb::bridge {
namespace {

std::atomic<int> g_destroyed{0};
std::atomic<std::thread::id> g_destroyer{};

struct Tracked {
  int id = 0;
  ~Tracked() {
    g_destroyed.fetch_add(1);
    g_destroyer.store(std::this_thread::get_id());
  }
};

TEST(RetireQueue, ObjectsAreDeletedByTheCollectingThreadNotTheRetiringOne) {
  g_destroyed = 0;
  RetireQueue<Tracked> q(4);
  std::vector<Tracked*> objects;
  for (int i = 0; i < 3; ++i) objects.push_back(new Tracked{i});

  std::thread rt([&] {
    test::AllocationCounter counter;
    for (Tracked* t : objects) EXPECT_TRUE(q.retire(t));
    EXPECT_EQ(counter.allocations(), 0u);
    EXPECT_EQ(counter.deallocations(), 0u);  // no delete on the "RT" thread
  });
  rt.join();
  EXPECT_EQ(g_destroyed.load(), 0);
  EXPECT_EQ(q.collect(), 3u);
  EXPECT_EQ(g_destroyed.load(), 3);
  EXPECT_EQ(g_destroyer.load(), std::this_thread::get_id());
}

TEST(RetireQueue, FullQueueKeepsOwnershipWithCaller) {
  g_destroyed = 0;
  {
    RetireQueue<Tracked> q(2);
    auto* a = new Tracked{1};
    auto* b = new Tracked{2};
    auto* c = new Tracked{3};
    EXPECT_TRUE(q.retire(a));
    EXPECT_TRUE(q.retire(b));
    EXPECT_EQ(q.free_slots(), 0u);
    EXPECT_FALSE(q.retire(c));
    EXPECT_EQ(q.rejected_total(), 1u);
    delete c;  // still ours
    EXPECT_EQ(g_destroyed.load(), 1);
  }  // destructor collects a and b
  EXPECT_EQ(g_destroyed.load(), 3);
}

}  // namespace
}  // namespace amb::bridge
