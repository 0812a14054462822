// Process-wide real-time setup, applied in main before any thread (ours or Cyclone DDS's)
// exists: locked memory, a small default thread stack, a malloc that neither trims nor unmaps
// nor grows an arena per thread, a heap reserved in every arena, and /dev/cpu_dma_latency held
// at 0. What took effect is read back from the kernel (/proc/self/status,
// pthread_getattr_default_np, the latency file) and from malloc (mallinfo2), not taken from
// return codes: under ASan and TSan mlockall returns 0 and locks nothing.
#pragma once

#include <cstddef>
#include <cstdint>

#include "ehlc/rt/realtime_setup.h"

namespace ehlc::rt {

struct ProcessRealtimeConfig {
  bool lock_memory = true;  ///< mlockall(MCL_CURRENT | MCL_FUTURE)
  /// pthread_setattr_default_np: the stack of every thread created afterwards without its own
  /// size (glibc's default follows RLIMIT_STACK, often 8 MiB, all of it locked by mlockall).
  /// Our threads prefault 256 KiB of theirs (ThreadRealtimeConfig::prefault_stack_bytes), so
  /// the stack is twice that: a 256 KiB stack overflows in the prefault itself. 0: unchanged.
  std::size_t default_stack_bytes = std::size_t{512} * 1024;
  bool tune_malloc = true;  ///< M_TRIM_THRESHOLD large, M_MMAP_MAX 0, M_ARENA_MAX `malloc_arenas`
  int malloc_arenas = 2;
  /// With tune_malloc: this many bytes allocated in each of the `malloc_arenas` arenas, every
  /// page written, and freed again, so that what any thread allocates later (a Cyclone DDS
  /// receive buffer is 1 MiB) comes from memory already locked and resident: no page fault on
  /// that thread, and no step in RSS (two hours' soaks without it each grew 1 MiB in one step,
  /// at 2527 s and 2543 s; docs/reliability.md, Soak). 0: none.
  std::size_t heap_reserve_bytes = std::size_t{8} * 1024 * 1024;
  bool hold_dma_latency = true;  ///< /dev/cpu_dma_latency at 0 us while the result lives
};

/// The open /dev/cpu_dma_latency: the kernel keeps the request as long as the file is open.
class DmaLatencyHold {
 public:
  DmaLatencyHold() noexcept = default;
  explicit DmaLatencyHold(int fd) noexcept : fd_(fd) {}
  DmaLatencyHold(DmaLatencyHold&& other) noexcept;
  DmaLatencyHold& operator=(DmaLatencyHold&& other) noexcept;
  DmaLatencyHold(const DmaLatencyHold&) = delete;
  DmaLatencyHold& operator=(const DmaLatencyHold&) = delete;
  ~DmaLatencyHold();
  [[nodiscard]] bool held() const noexcept { return fd_ >= 0; }

 private:
  int fd_ = -1;
};

/// What the kernel says after the setup.
struct ProcessKernelView {
  std::int64_t vm_lck_kib = -1;         ///< VmLck in /proc/self/status; -1: not read
  std::int64_t vm_rss_kib = -1;         ///< VmRSS
  std::size_t default_stack_bytes = 0;  ///< pthread_getattr_default_np
  std::int64_t dma_latency_us = -1;     ///< read back from /dev/cpu_dma_latency; -1: not held
};

struct ProcessRealtimeResult {
  RealtimeReport report;  ///< lines named "process: ..."
  ProcessKernelView kernel;
  DmaLatencyHold dma_latency;  ///< keep it for the process's life
};

/// Applies `config` to the calling process; call it first in main's command, before any thread
/// starts. Never throws for a refused setting: the report says which and why.
[[nodiscard]] ProcessRealtimeResult apply_realtime_to_process(const ProcessRealtimeConfig& config);

/// VmLck and VmRSS of /proc/self/status in KiB (-1 for a field it cannot read).
[[nodiscard]] ProcessKernelView read_process_memory();

/// The heap as malloc counts it over every arena (mallinfo2): what it took from the system,
/// what is allocated, what is free. Heap in use is the leak measure that a reserve
/// (heap_reserve_bytes) does not hide, as it hides growth from RSS. It takes every arena's
/// lock: never on the fast thread. All 0 where a sanitizer's allocator answers instead.
struct HeapView {
  std::size_t system_bytes = 0;  ///< mallinfo2 arena + hblkhd
  std::size_t in_use_bytes = 0;  ///< uordblks + hblkhd
  std::size_t free_bytes = 0;    ///< fordblks
};
[[nodiscard]] HeapView read_heap() noexcept;

}  // namespace ehlc::rt
