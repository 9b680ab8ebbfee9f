#include "rt/loop/rt_policy.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>

namespace amb::loop {

namespace {

std::string errno_text(const std::string& what, int err) { return what + ": " + std::strerror(err); }

const char* policy_name(int policy) {
  switch (policy) {
    case SCHED_FIFO: return "SCHED_FIFO";
    case SCHED_RR: return "SCHED_RR";
    case SCHED_OTHER: return "SCHED_OTHER";
#ifdef SCHED_BATCH
    case SCHED_BATCH: return "SCHED_BATCH";
#endif
#ifdef SCHED_IDLE
    case SCHED_IDLE: return "SCHED_IDLE";
#endif
    default: return "unknown";
  }
}

// Fills policy, priority and cpu from the thread's current settings.
void read_current(RtPolicyReport& r) {
  int policy = SCHED_OTHER;
  sched_param sp{};
  if (pthread_getschedparam(pthread_self(), &policy, &sp) == 0) {
    r.policy = policy_name(policy);
    r.priority = sp.sched_priority;
  }
  cpu_set_t set;
  CPU_ZERO(&set);
  if (pthread_getaffinity_np(pthread_self(), sizeof(set), &set) == 0 && CPU_COUNT(&set) == 1) {
    for (int c = 0; c < CPU_SETSIZE; ++c)
      if (CPU_ISSET(c, &set)) r.cpu = c;
  } else {
    r.cpu = -1;
  }
}

}  // namespace

std::string RtPolicyReport::summary() const {
  std::string s = policy + " prio=" + std::to_string(priority) + " cpu=" + (cpu < 0 ? "any" : std::to_string(cpu)) +
                  " mlock=" + (memory_locked ? "yes" : "no");
  for (const std::string* e : {&sched_error, &mlock_error, &affinity_error})
    if (!e->empty()) s += " [" + *e + "]";
  return s;
}

// One frame of the maximum size; only the `bytes` nearest to the caller's
// frame (the top of the array: the stack grows down) are touched, one write
// per 256 bytes (less than any page size). noinline keeps it a real frame.
__attribute__((noinline)) std::size_t prefault_stack(std::size_t bytes) noexcept {
  constexpr std::size_t kMax = 1024 * 1024;
  unsigned char frame[kMax];
  const std::size_t n = bytes < kMax ? bytes : kMax;
  for (std::size_t i = kMax - n; i < kMax; i += 256) frame[i] = 0;
  frame[kMax - 1] = 0;
  // The writes must happen: the asm "reads" the whole frame.
  __asm__ __volatile__("" : : "r"(frame) : "memory");
  return n;
}

RtPolicyReport apply_rt_policy(const RtPolicyRequest& request) {
  RtPolicyReport r;

  if (request.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      r.memory_locked = true;
    } else {
      r.mlock_error = errno_text("mlockall(MCL_CURRENT|MCL_FUTURE)", errno);
    }
  }
  if (request.prefault_stack_bytes > 0) r.stack_prefaulted_bytes = prefault_stack(request.prefault_stack_bytes);

  if (request.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    if (request.cpu >= CPU_SETSIZE) {
      r.affinity_error = "cpu " + std::to_string(request.cpu) + " out of range";
    } else {
      CPU_SET(request.cpu, &set);
      const int err = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
      if (err != 0) r.affinity_error = errno_text("pthread_setaffinity_np(cpu " + std::to_string(request.cpu) + ")", err);
    }
  }

  if (request.fifo) {
    const int lo = sched_get_priority_min(SCHED_FIFO), hi = sched_get_priority_max(SCHED_FIFO);
    if (request.priority < lo || request.priority > hi) {
      r.sched_error = "SCHED_FIFO priority " + std::to_string(request.priority) + " outside [" + std::to_string(lo) +
                      ", " + std::to_string(hi) + "]";
    } else {
      sched_param sp{};
      sp.sched_priority = request.priority;
      const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
      if (err != 0)
        r.sched_error = errno_text("pthread_setschedparam(SCHED_FIFO, " + std::to_string(request.priority) + ")", err);
    }
  }

  // Report what is actually in force, not what we asked for.
  read_current(r);
  return r;
}

RtPolicyReport query_rt_policy() {
  RtPolicyReport r;
  read_current(r);
  return r;
}

}  // namespace amb::loop
