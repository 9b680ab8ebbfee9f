#include "rt/loop/rt_policy.hpp"

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>

#include <thread>

namespace amb::loop {
namespace {

// Whether SCHED_FIFO is granted depends on the machine (capabilities,
// container); the test asserts that the report tells the truth either way.
TEST(RtPolicy, ReportMatchesWhatTheKernelSays) {
  RtPolicyRequest req;
  req.priority = 10;
  req.lock_memory = false;  // keep the test process unlocked
  RtPolicyReport r;
  int policy = -1;
  sched_param sp{};
  std::thread t([&] {
    r = apply_rt_policy(req);
    pthread_getschedparam(pthread_self(), &policy, &sp);
  });
  t.join();
  if (r.realtime()) {
    EXPECT_EQ(policy, SCHED_FIFO);
    EXPECT_EQ(r.priority, 10);
    EXPECT_EQ(sp.sched_priority, 10);
    EXPECT_TRUE(r.sched_error.empty());
  } else {
    EXPECT_NE(policy, SCHED_FIFO);
    EXPECT_EQ(r.policy, "SCHED_OTHER");
    EXPECT_FALSE(r.sched_error.empty());  // says why
  }
  EXPECT_GE(r.stack_prefaulted_bytes, req.prefault_stack_bytes);
  EXPECT_FALSE(r.summary().empty());
  RecordProperty("policy", r.summary());
}

TEST(RtPolicy, RefusedRequestsAreReportedNotThrown) {
  RtPolicyRequest req;
  req.priority = 500;  // outside 1..99
  req.cpu = 100000;    // no such CPU
  req.lock_memory = false;
  RtPolicyReport r;
  std::thread t([&] { r = apply_rt_policy(req); });
  t.join();
  EXPECT_EQ(r.policy, "SCHED_OTHER");
  EXPECT_NE(r.sched_error.find("priority 500"), std::string::npos) << r.sched_error;
  EXPECT_FALSE(r.affinity_error.empty());
  EXPECT_EQ(r.cpu, -1);
}

TEST(RtPolicy, PinsToAnAllowedCpu) {
  cpu_set_t set;
  CPU_ZERO(&set);
  ASSERT_EQ(sched_getaffinity(0, sizeof(set), &set), 0);
  int cpu = -1;
  for (int c = 0; c < CPU_SETSIZE && cpu < 0; ++c)
    if (CPU_ISSET(c, &set)) cpu = c;
  RtPolicyRequest req;
  req.fifo = false;
  req.lock_memory = false;
  req.cpu = cpu;
  RtPolicyReport r;
  std::thread t([&] { r = apply_rt_policy(req); });
  t.join();
  EXPECT_TRUE(r.affinity_error.empty()) << r.affinity_error;
  EXPECT_EQ(r.cpu, cpu);
}

}  // namespace
}  // namespace amb::loop
