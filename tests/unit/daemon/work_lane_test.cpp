// The HTTP server's handler lanes without sockets: bounded queue, waiting
// time limit, separation of lanes, nice value, stop with a job still running.
#include "daemon/net/work_lane.hpp"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <condition_variable>
#include <future>
#include <mutex>
#include <thread>

namespace amb::daemon {
namespace {

using namespace std::chrono_literals;

/// A gate jobs wait at until the test opens it (shared: a detached lane
/// thread may still hold it when the test ends).
struct Gate {
  std::mutex m;
  std::condition_variable cv;
  bool open = false;
  void wait() {
    std::unique_lock l(m);
    cv.wait(l, [&] { return open; });
  }
  void release() {
    {
      std::lock_guard l(m);
      open = true;
    }
    cv.notify_all();
  }
};

WorkLaneOptions opts(const char* name, int threads, std::size_t queue = 0, std::chrono::milliseconds wait = 0ms) {
  WorkLaneOptions o;
  o.name = name;
  o.threads = threads;
  o.max_queued = queue;
  o.max_wait = wait;
  return o;
}

/// Waits until `lane` reports `running` jobs (they took a thread).
void wait_running(const WorkLane& lane, std::size_t running) {
  for (int i = 0; i < 5000 && lane.stats().running < running; ++i) std::this_thread::sleep_for(1ms);
  ASSERT_EQ(lane.stats().running, running);
}

TEST(WorkLane, ControlLaneAnswersWhileEveryComputeThreadIsBusy) {
  auto gate = std::make_shared<Gate>();
  WorkLane compute(opts("compute", 2, 16));
  WorkLane control(opts("control", 1));
  for (int i = 0; i < 6; ++i) ASSERT_EQ(compute.submit([gate] { gate->wait(); }), WorkLane::Admission::kQueued);
  wait_running(compute, 2);
  std::promise<void> done;
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(control.submit([&] { done.set_value(); }), WorkLane::Admission::kQueued);
  // Logical, not a timing bound: the control job ran while all compute jobs still wait at the gate.
  ASSERT_EQ(done.get_future().wait_for(10s), std::future_status::ready);
  std::printf("control job answered in %.3f ms with 2 compute jobs running and 4 queued\n",
              std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  EXPECT_EQ(compute.stats().running, 2u);
  EXPECT_EQ(compute.stats().queued, 4u);
  gate->release();
}

TEST(WorkLane, RefusesBeyondTheQueueLimit) {
  auto gate = std::make_shared<Gate>();
  WorkLane lane(opts("compute", 1, 2));
  std::atomic<int> ran{0};
  ASSERT_EQ(lane.submit([gate, &ran] { gate->wait(); ++ran; }), WorkLane::Admission::kQueued);
  wait_running(lane, 1);
  EXPECT_EQ(lane.submit([&] { ++ran; }), WorkLane::Admission::kQueued);
  EXPECT_EQ(lane.submit([&] { ++ran; }), WorkLane::Admission::kQueued);
  EXPECT_EQ(lane.submit([&] { ++ran; }), WorkLane::Admission::kFull);
  EXPECT_EQ(lane.stats().refused, 1u);
  EXPECT_GE(lane.retry_after_s(), 1);
  gate->release();
  for (int i = 0; i < 5000 && lane.stats().completed < 3; ++i) std::this_thread::sleep_for(1ms);
  EXPECT_EQ(ran.load(), 3);
  EXPECT_EQ(lane.submit([&] { ++ran; }), WorkLane::Admission::kQueued);  // room again
}

TEST(WorkLane, AJobThatWaitedTooLongIsNotRun) {
  auto gate = std::make_shared<Gate>();
  WorkLane lane(opts("compute", 1, 8, 50ms));
  std::atomic<int> ran{0}, expired{0};
  ASSERT_EQ(lane.submit([gate] { gate->wait(); }), WorkLane::Admission::kQueued);
  wait_running(lane, 1);
  ASSERT_EQ(lane.submit([&] { ++ran; }, [&] { ++expired; }), WorkLane::Admission::kQueued);
  std::this_thread::sleep_for(120ms);  // the second job now waited > 50 ms
  gate->release();
  for (int i = 0; i < 5000 && lane.stats().expired < 1; ++i) std::this_thread::sleep_for(1ms);
  EXPECT_EQ(ran.load(), 0);
  EXPECT_EQ(expired.load(), 1);
  // A job that did not wait runs.
  ASSERT_EQ(lane.submit([&] { ++ran; }, [&] { ++expired; }), WorkLane::Admission::kQueued);
  for (int i = 0; i < 5000 && ran.load() < 1; ++i) std::this_thread::sleep_for(1ms);
  EXPECT_EQ(ran.load(), 1);
  EXPECT_EQ(expired.load(), 1);
}

TEST(WorkLane, ComputeThreadsRunAtAHigherNiceValue) {
  errno = 0;
  const int base = ::getpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)));
  ASSERT_EQ(errno, 0);
  WorkLaneOptions o = opts("compute", 1);
  o.nice = 5;
  WorkLane lane(o);
  std::promise<int> nice;
  lane.submit([&] { nice.set_value(::getpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)))); });
  EXPECT_EQ(nice.get_future().get(), std::min(19, base + 5));
}

TEST(WorkLane, StopLeavesAStuckJobDetachedAndDropsTheQueue) {
  auto gate = std::make_shared<Gate>();
  auto ran_after = std::make_shared<std::atomic<int>>(0);
  {
    WorkLane lane(opts("compute", 1, 8));
    lane.submit([gate] { gate->wait(); });
    wait_running(lane, 1);
    lane.submit([ran_after] { ++*ran_after; });
    EXPECT_FALSE(lane.stop(50ms));  // the first job is still at the gate
    EXPECT_EQ(lane.submit([] {}), WorkLane::Admission::kStopped);
  }  // the destructor does not wait for the detached job
  gate->release();
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(ran_after->load(), 0);  // the queued job was dropped, not run
  WorkLane idle(opts("control", 2));
  EXPECT_TRUE(idle.stop(1s));
}

}  // namespace
}  // namespace amb::daemon
