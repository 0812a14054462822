// Counts heap calls, and mutex locks, made by the current thread while a guard is alive, so a
// test can show that a scope (inference, a learning update, a control tick) allocates nothing
// and takes no lock.
//
// The counting replaces malloc, calloc, realloc, free, aligned allocation and the global
// operator new/delete in the test executable (alloc_guard.cpp). Sanitizer builds bring
// their own allocator, so there the guard is not available: AllocationGuard::available()
// is false and tests that need it skip with that reason.
#pragma once

#include <cstddef>

namespace ehlc::test {

class AllocationGuard {
 public:
  AllocationGuard() noexcept;
  ~AllocationGuard();
  AllocationGuard(const AllocationGuard&) = delete;
  AllocationGuard& operator=(const AllocationGuard&) = delete;

  /// Heap calls (allocations and frees) counted on this thread since construction.
  [[nodiscard]] std::size_t calls() const noexcept;
  /// pthread_mutex_lock / trylock calls counted on this thread since construction.
  [[nodiscard]] std::size_t lock_calls() const noexcept;

  /// Whether counting works in this build.
  static bool available() noexcept;

 private:
  std::size_t start_;
  std::size_t lock_start_;
};

}  // namespace ehlc::test
