// Counting allocator for the "the RT path never allocates" tests.
//
// Linking counting_allocator.cpp into a test executable replaces, for the whole
// process:
//  - every global operator new / delete (plain, array, nothrow, aligned,
//    sized), and
//  - the C allocator entry points malloc, calloc, realloc, free, memalign,
//    aligned_alloc, posix_memalign, valloc, pvalloc (forwarded to glibc's
//    __libc_* implementations, the same trick as Drake's LimitMalloc).
// The C hooks matter: Eigen allocates with std::malloc, not operator new, so
// counting only operator new would miss exactly the allocations we care about.
//
// Counts are kept per thread (constinit thread_local, no allocation and no
// lock to count), so an AllocationCounter on the RT thread is not disturbed by
// the daemon thread allocating next to it. A guard reports what happened on its
// own thread between its construction and the query.
//
// EIGEN_RUNTIME_NO_MALLOC is a per-translation-unit macro; a test TU that
// defines it before including Eigen can additionally use EigenNoMallocScope
// (below) to make Eigen assert on any heap allocation inside that TU. The
// counting allocator is the primary proof because it sees every allocation,
// from every TU and library.
#pragma once

#include <cstdint>

namespace amb::test {

/// Per-thread allocation statistics since thread start.
struct AllocationTotals {
  std::uint64_t allocations = 0;    ///< successful calls of any allocating entry point
  std::uint64_t deallocations = 0;  ///< calls of free/delete with a non-null pointer
  std::uint64_t bytes = 0;          ///< bytes requested by those allocations
};

/// Totals of the calling thread.
AllocationTotals thread_allocation_totals() noexcept;

/// True when the replacement allocator is linked in and active (it is, if this
/// header's .cpp is part of the executable). Tests assert it so that a build
/// that lost the replacement cannot pass vacuously.
bool counting_allocator_installed() noexcept;

/// Scoped counter, in the spirit of Drake's LimitMalloc: counts what the
/// calling thread allocates and frees while it is alive.
class AllocationCounter {
 public:
  AllocationCounter() noexcept : start_(thread_allocation_totals()) {}
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;

  [[nodiscard]] std::uint64_t allocations() const noexcept {
    return thread_allocation_totals().allocations - start_.allocations;
  }
  [[nodiscard]] std::uint64_t deallocations() const noexcept {
    return thread_allocation_totals().deallocations - start_.deallocations;
  }
  [[nodiscard]] std::uint64_t bytes() const noexcept { return thread_allocation_totals().bytes - start_.bytes; }

 private:
  AllocationTotals start_;
};

/// Keeps the compiler from proving a pointer unused (and so from eliding a
/// new/delete pair in a self-test of the counter).
inline void escape(void* p) noexcept { __asm__ __volatile__("" : : "g"(p) : "memory"); }

}  // namespace amb::test

#ifdef EIGEN_RUNTIME_NO_MALLOC
#include <Eigen/Core>
namespace amb::test {
/// While alive, Eigen code compiled in this TU asserts on heap allocation.
/// Needs EIGEN_RUNTIME_NO_MALLOC defined (and NDEBUG undefined, since Eigen's
/// check is an eigen_assert) before the first Eigen include of the TU.
class EigenNoMallocScope {
 public:
  EigenNoMallocScope() noexcept : previous_(Eigen::internal::is_malloc_allowed()) {
    Eigen::internal::set_is_malloc_allowed(false);
  }
  ~EigenNoMallocScope() { Eigen::internal::set_is_malloc_allowed(previous_); }
  EigenNoMallocScope(const EigenNoMallocScope&) = delete;
  EigenNoMallocScope& operator=(const EigenNoMallocScope&) = delete;

 private:
  bool previous_;
};
}  // namespace amb::test
#endif
