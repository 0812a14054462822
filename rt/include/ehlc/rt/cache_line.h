// How far apart the runtime keeps data that different threads write: 128 bytes. A cache line
// is 64 bytes on x86-64 and most ARM cores, but x86's adjacent-line prefetcher fetches lines in
// 128-byte pairs, so two atomics 64 bytes apart still bounce between the cores that write them
// (std::hardware_destructive_interference_size says 64 and does not know the prefetcher).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>

namespace ehlc::rt {

inline constexpr std::size_t kFalseSharingRange = 128;

// What the threads exchange through atomics must never take a lock inside std::atomic.
static_assert(std::atomic<std::uint64_t>::is_always_lock_free, "64-bit atomics take a lock on this target");
static_assert(std::atomic<std::uint32_t>::is_always_lock_free, "32-bit atomics take a lock on this target");
static_assert(std::atomic<bool>::is_always_lock_free, "atomic<bool> takes a lock on this target");
static_assert(std::atomic<const void*>::is_always_lock_free, "atomic pointers take a lock on this target");

}  // namespace ehlc::rt
