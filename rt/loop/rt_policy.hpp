// Real-time policy of the loop thread: what we ask the OS for, and what we got.
//
// cyclictest's recipe (DESIGN.md §3): lock all current and future memory
// (mlockall), touch the stack the loop will use so no page fault happens inside
// a tick, run SCHED_FIFO at a fixed priority, pin the thread to one CPU. Any of
// these can be refused (no CAP_SYS_NICE / CAP_IPC_LOCK in a container or CI,
// an RLIMIT_MEMLOCK too small, a CPU that does not exist). That is not an
// error: the loop then runs under SCHED_OTHER and the report says exactly what
// was obtained and why not, for /health and every run's metadata. The caller
// logs the report once; this module never prints.
//
// apply_rt_policy() affects the *calling thread* (scheduling, affinity) and
// the whole process (mlockall). Call it on the loop thread before the first
// tick. It allocates (strings in the report) and must not be called from
// inside the loop.
#pragma once

#include <cstddef>
#include <string>

namespace amb::loop {

struct RtPolicyRequest {
  bool lock_memory = true;             ///< mlockall(MCL_CURRENT | MCL_FUTURE)
  std::size_t prefault_stack_bytes = 256 * 1024;  ///< stack touched before the loop
  bool fifo = true;                    ///< try SCHED_FIFO
  int priority = 80;                   ///< SCHED_FIFO priority (1..99)
  int cpu = -1;                        ///< pin to this CPU; -1: leave affinity alone
};

struct RtPolicyReport {
  std::string policy = "SCHED_OTHER";  ///< policy actually in force after the call
  int priority = 0;                    ///< its priority (0 for SCHED_OTHER)
  int cpu = -1;                        ///< CPU pinned to, -1 when not pinned
  bool memory_locked = false;          ///< mlockall succeeded
  std::size_t stack_prefaulted_bytes = 0;
  /// Why a request was not granted (empty when granted or not asked for),
  /// e.g. "sched_setscheduler(SCHED_FIFO, 80): Operation not permitted".
  std::string sched_error, mlock_error, affinity_error;

  [[nodiscard]] bool realtime() const noexcept { return policy == "SCHED_FIFO"; }
  /// One line for logs and run metadata: "SCHED_FIFO prio=80 cpu=1 mlock=yes".
  [[nodiscard]] std::string summary() const;
};

/// Applies `request` to the calling thread (and mlockall to the process);
/// never throws for a refused privilege, reports it instead.
RtPolicyReport apply_rt_policy(const RtPolicyRequest& request);

/// The calling thread's current policy, priority and (single) CPU, without
/// changing anything.
RtPolicyReport query_rt_policy();

/// Touches `bytes` of stack below the caller's frame so those pages are
/// resident (and, after mlockall, locked); at most 1 MiB (the loop thread needs
/// a stack larger than that, the glibc default is 8 MiB). Returns the bytes
/// touched.
std::size_t prefault_stack(std::size_t bytes) noexcept;

}  // namespace amb::loop
