// Heap-allocation counter for tests: the global new/delete family and the C allocator are replaced.
// Link alloc_counter.cpp into one executable only; counting happens only while an AllocScope lives.
#pragma once

#include <cstddef>

namespace cms::test {

//! While at least one scope is alive, every allocation and release through
//! operator new/delete (all forms) and malloc/calloc/realloc/free/aligned_alloc/
//! posix_memalign/memalign/valloc/pvalloc is counted, from any thread: a stray
//! allocation on a helper thread must not go unnoticed either. Under AddressSanitizer the
//! allocator stays ASan's and the same calls are counted by its allocator hooks.
//! Counts are process-wide, so nested scopes each see everything since they began.
class AllocScope {
 public:
  AllocScope() noexcept;
  ~AllocScope();
  AllocScope(const AllocScope&) = delete;
  AllocScope& operator=(const AllocScope&) = delete;

  //! Allocation calls (including realloc) since this scope began.
  [[nodiscard]] std::size_t allocations() const noexcept;
  //! Release calls (free/delete of a non-null pointer) since this scope began.
  [[nodiscard]] std::size_t deallocations() const noexcept;
  //! Bytes requested by those allocation calls.
  [[nodiscard]] std::size_t bytes() const noexcept;

 private:
  std::size_t alloc0_;
  std::size_t free0_;
  std::size_t bytes0_;
};

//! Keeps the compiler from proving an allocation dead and eliding it (C++14
//! allows eliding new/delete pairs; GCC also drops malloc/free pairs), which
//! would make the counter's self-test pass or fail for the wrong reason.
inline void escape(const void* p) noexcept { asm volatile("" : : "g"(p) : "memory"); }

}  // namespace cms::test
