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

/// Contended mutex waits of the threads with a given name (prctl PR_GET_NAME), process-wide:
/// for every pthread_mutex_lock that found the mutex held (a trylock failed first), how long the
/// thread waited for it. Whether a real-time thread ever waits behind a lock's holder, for
/// bench_dds (priority inversion: Cyclone's mutexes have no priority inheritance). Off until
/// watch(); the cost while on is a trylock per lock, and the clock and the name only on a wait.
struct LockWaits {
  std::size_t count = 0;     ///< contended locks
  std::size_t total_ns = 0;  ///< time spent waiting in them
  std::size_t max_ns = 0;    ///< the longest wait
};

class LockWaitProbe {
 public:
  static constexpr int kSlots = 4;
  /// From now on, count the waits of the threads named `name` (at most 15 characters) in `slot`
  /// (0 .. kSlots - 1), from zero.
  static void watch(int slot, const char* name) noexcept;
  /// Stops every slot; their counts stay readable.
  static void stop() noexcept;
  [[nodiscard]] static LockWaits read(int slot) noexcept;
};

}  // namespace ehlc::test
