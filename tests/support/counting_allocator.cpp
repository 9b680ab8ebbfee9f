// Replacement allocator that counts per thread; see counting_allocator.hpp.
//
// Every allocating entry point funnels into counted_alloc()/counted_free(),
// which bump constinit thread_local integers (static TLS in the executable: no
// allocation, no lock, no __tls_get_addr) and forward to glibc's __libc_*
// functions. glibc >= 2.34 dropped the malloc hooks but still exports the
// __libc_* entry points, which is what Drake's LimitMalloc relies on too.
// Not compatible with sanitizers that interpose malloc themselves.
#include "counting_allocator.hpp"

#include <cerrno>
#include <cstddef>
#include <cstdlib>
#include <new>

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void* __libc_valloc(std::size_t size);
void* __libc_pvalloc(std::size_t size);
void __libc_free(void* p);
}

namespace {

constinit thread_local std::uint64_t t_allocations = 0;
constinit thread_local std::uint64_t t_deallocations = 0;
constinit thread_local std::uint64_t t_bytes = 0;

inline void note_alloc(void* p, std::size_t size) noexcept {
  if (p != nullptr) {
    ++t_allocations;
    t_bytes += size;
  }
}

inline void note_free(void* p) noexcept {
  if (p != nullptr) ++t_deallocations;
}

void* new_impl(std::size_t size) {
  void* p = __libc_malloc(size == 0 ? 1 : size);
  if (p == nullptr) throw std::bad_alloc();
  note_alloc(p, size);
  return p;
}

void* new_aligned_impl(std::size_t size, std::align_val_t al) {
  void* p = __libc_memalign(static_cast<std::size_t>(al), size == 0 ? 1 : size);
  if (p == nullptr) throw std::bad_alloc();
  note_alloc(p, size);
  return p;
}

void* new_nothrow_impl(std::size_t size) noexcept {
  void* p = __libc_malloc(size == 0 ? 1 : size);
  note_alloc(p, size);
  return p;
}

void* new_aligned_nothrow_impl(std::size_t size, std::align_val_t al) noexcept {
  void* p = __libc_memalign(static_cast<std::size_t>(al), size == 0 ? 1 : size);
  note_alloc(p, size);
  return p;
}

void delete_impl(void* p) noexcept {
  note_free(p);
  __libc_free(p);
}

}  // namespace

namespace amb::test {

AllocationTotals thread_allocation_totals() noexcept {
  return AllocationTotals{t_allocations, t_deallocations, t_bytes};
}

bool counting_allocator_installed() noexcept {
  // A real probe rather than a constant: allocate through malloc and see the
  // thread's counter move.
  const std::uint64_t before = t_allocations;
  void* p = std::malloc(16);
  escape(p);
  std::free(p);
  return t_allocations == before + 1;
}

}  // namespace amb::test

// ---- C allocator ----

extern "C" {

void* malloc(std::size_t size) noexcept {
  void* p = __libc_malloc(size);
  note_alloc(p, size);
  return p;
}

void* calloc(std::size_t n, std::size_t size) noexcept {
  void* p = __libc_calloc(n, size);
  note_alloc(p, n * size);
  return p;
}

void* realloc(void* old, std::size_t size) noexcept {
  void* p = __libc_realloc(old, size);
  // realloc(p, 0) frees; realloc(nullptr, n) allocates; anything else may move.
  if (old == nullptr) {
    note_alloc(p, size);
  } else if (size == 0) {
    note_free(old);
  } else if (p != nullptr) {
    note_alloc(p, size);
    note_free(old);
  }
  return p;
}

void free(void* p) noexcept {
  note_free(p);
  __libc_free(p);
}

void* memalign(std::size_t alignment, std::size_t size) noexcept {
  void* p = __libc_memalign(alignment, size);
  note_alloc(p, size);
  return p;
}

void* aligned_alloc(std::size_t alignment, std::size_t size) noexcept {
  void* p = __libc_memalign(alignment, size);
  note_alloc(p, size);
  return p;
}

int posix_memalign(void** out, std::size_t alignment, std::size_t size) noexcept {
  if (alignment < sizeof(void*) || (alignment & (alignment - 1)) != 0) return EINVAL;
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return ENOMEM;
  note_alloc(p, size);
  *out = p;
  return 0;
}

void* valloc(std::size_t size) noexcept {
  void* p = __libc_valloc(size);
  note_alloc(p, size);
  return p;
}

void* pvalloc(std::size_t size) noexcept {
  void* p = __libc_pvalloc(size);
  note_alloc(p, size);
  return p;
}

}  // extern "C"

// ---- C++ operator new / delete, all replaceable forms ----

void* operator new(std::size_t size) { return new_impl(size); }
void* operator new[](std::size_t size) { return new_impl(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept { return new_nothrow_impl(size); }
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept { return new_nothrow_impl(size); }
void* operator new(std::size_t size, std::align_val_t al) { return new_aligned_impl(size, al); }
void* operator new[](std::size_t size, std::align_val_t al) { return new_aligned_impl(size, al); }
void* operator new(std::size_t size, std::align_val_t al, const std::nothrow_t&) noexcept {
  return new_aligned_nothrow_impl(size, al);
}
void* operator new[](std::size_t size, std::align_val_t al, const std::nothrow_t&) noexcept {
  return new_aligned_nothrow_impl(size, al);
}

void operator delete(void* p) noexcept { delete_impl(p); }
void operator delete[](void* p) noexcept { delete_impl(p); }
void operator delete(void* p, std::size_t) noexcept { delete_impl(p); }
void operator delete[](void* p, std::size_t) noexcept { delete_impl(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { delete_impl(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { delete_impl(p); }
void operator delete(void* p, std::align_val_t) noexcept { delete_impl(p); }
void operator delete[](void* p, std::align_val_t) noexcept { delete_impl(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { delete_impl(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { delete_impl(p); }
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept { delete_impl(p); }
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept { delete_impl(p); }
