#include "ehlc/rt/process_setup.h"

#include <fcntl.h>
#include <malloc.h>
#include <pthread.h>
#include <sys/mman.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <exception>
#include <fstream>
#include <iterator>
#include <latch>
#include <memory>
#include <new>
#include <string>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

namespace ehlc::rt {
namespace {

constexpr const char* kWho = "process: ";

std::string errno_text(int err) { return std::generic_category().message(err); }

// The line of /proc/self/status that starts with `key` ("VmLck:"), in KiB.
std::int64_t status_kib(const std::string& text, const char* key) {
  const std::size_t at = text.find(std::string("\n") + key);
  if (at == std::string::npos) return -1;
  try {
    return std::stoll(text.substr(at + 1 + std::char_traits<char>::length(key)));
  } catch (const std::exception&) {
    return -1;
  }
}

void lock_memory(RealtimeReport& r) {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    r.not_applied.push_back(std::string(kWho) + "mlockall: " + errno_text(errno) +
                            " (needs CAP_IPC_LOCK or a memlock limit)");
    return;
  }
  // The return code is not the proof: the kernel's count of locked pages is.
  const ProcessKernelView m = read_process_memory();
  if (m.vm_lck_kib > 0) {
    r.applied.push_back(std::string(kWho) + "mlockall(MCL_CURRENT | MCL_FUTURE): VmLck " +
                        std::to_string(m.vm_lck_kib) + " kB of VmRSS " + std::to_string(m.vm_rss_kib) + " kB");
  } else {
    r.not_applied.push_back(std::string(kWho) + "mlockall returned 0 but VmLck is " + std::to_string(m.vm_lck_kib) +
                            " kB: nothing is locked (ASan and TSan make mlockall a no-op)");
  }
}

void set_default_stack(std::size_t bytes, RealtimeReport& r, std::size_t& read_back) {
#if defined(__SANITIZE_THREAD__)
  // TSan's pthread_create refuses every thread (EINVAL) once the default attributes are set.
  (void)bytes;
  (void)read_back;
  r.not_applied.push_back(std::string(kWho) + "default thread stack: not under TSan, whose pthread_create then fails");
  return;
#endif
  pthread_attr_t attr;
  int err = pthread_attr_init(&attr);
  if (err == 0) err = pthread_attr_setstacksize(&attr, bytes);
  if (err == 0) err = pthread_setattr_default_np(&attr);
  (void)pthread_attr_destroy(&attr);
  if (err == 0 && pthread_getattr_default_np(&attr) == 0) {
    (void)pthread_attr_getstacksize(&attr, &read_back);
    (void)pthread_attr_destroy(&attr);
  }
  const std::string what = std::string(kWho) + "default thread stack " + std::to_string(bytes / 1024) + " KiB";
  if (err != 0) {
    r.not_applied.push_back(what + ": " + errno_text(err));
  } else if (read_back != bytes) {
    r.not_applied.push_back(what + ": the default reads back as " + std::to_string(read_back) + " bytes");
  } else {
    r.applied.push_back(what + " (pthread_getattr_default_np)");
  }
}

void tune_malloc(int arenas, RealtimeReport& r) {
  // mallopt returns 1 on success. Never give memory back (a later fault would page it in
  // again), never mmap a block (munmap on free), and a bounded number of arenas: glibc's
  // per-thread 64 MiB arenas are what mlockall would lock.
  // NOLINTBEGIN(concurrency-mt-unsafe): called before any other thread exists (main's first step)
  const bool trim = mallopt(M_TRIM_THRESHOLD, 1 << 30) == 1;
  const bool mmap = mallopt(M_MMAP_MAX, 0) == 1;
  const bool arena = mallopt(M_ARENA_MAX, arenas) == 1;
  // NOLINTEND(concurrency-mt-unsafe): the three calls above, before any other thread
  if (trim && mmap && arena) {
    r.applied.push_back(std::string(kWho) + "mallopt: no trimming, no mmap'd blocks, at most " +
                        std::to_string(arenas) + " arenas");
  } else {
    r.not_applied.push_back(std::string(kWho) + "mallopt refused:" + (trim ? "" : " M_TRIM_THRESHOLD") +
                            (mmap ? "" : " M_MMAP_MAX") + (arena ? "" : " M_ARENA_MAX"));
  }
}

// `bytes` allocated in the calling thread's arena with every page written; freed with the result.
std::unique_ptr<char[]> touched_block(std::size_t bytes) {
  auto block = std::make_unique_for_overwrite<char[]>(bytes);
  const auto page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
  volatile char* const c = block.get();  // volatile: the writes are the point
  for (std::size_t i = 0; i < bytes; i += page) c[i] = 0;
  return block;
}

void reserve_heap(std::size_t bytes, int arenas, RealtimeReport& r) {
  const std::string what = std::string(kWho) + "heap reserve " + std::to_string(bytes / 1024) + " KiB in each of " +
                           std::to_string(arenas) + " arenas";
  const HeapView before = read_heap();
  // The main arena from this thread; the others from threads that hold their blocks until
  // every one has its own (a thread allocating while another holds an arena gets a new one up
  // to M_ARENA_MAX), then free them and end: their arenas keep the memory (no trimming) for the
  // threads that take them over.
  const auto others = static_cast<std::size_t>(arenas > 1 ? arenas - 1 : 0);
  std::latch all_hold(static_cast<std::ptrdiff_t>(others));
  std::atomic<bool> helper_failed{false};
  std::vector<std::thread> threads;
  std::string error;
  try {
    threads.reserve(others);
    for (std::size_t i = 0; i < others; ++i) {
      threads.emplace_back([bytes, &all_hold, &helper_failed] {
        std::unique_ptr<char[]> block;
        try {
          block = touched_block(bytes);
        } catch (const std::bad_alloc&) {
          helper_failed.store(true);
        }
        all_hold.arrive_and_wait();
      });
    }
  } catch (const std::exception& e) {
    error = e.what();  // a thread that could not start (or no room for them)
  }
  // The threads that never started never arrive: count them, so that those that did can end.
  all_hold.count_down(static_cast<std::ptrdiff_t>(others - threads.size()));
  for (std::thread& t : threads) t.join();
  if (helper_failed.load()) error = "a helper thread's block: std::bad_alloc";
  if (error.empty()) {
    try {
      (void)touched_block(bytes);
    } catch (const std::bad_alloc& e) {
      error = e.what();
    }
  }
  if (!error.empty()) {
    r.not_applied.push_back(what + ": " + error);
    return;
  }
  // The proof is malloc's own count: the reserve is free heap now.
  const HeapView after = read_heap();
  const std::size_t wanted = bytes * static_cast<std::size_t>(arenas);
  const std::string counted = " (mallinfo2: free heap " + std::to_string(before.free_bytes / 1024) + " KiB before, " +
                              std::to_string(after.free_bytes / 1024) + " KiB after)";
  if (after.free_bytes >= wanted) {
    r.applied.push_back(what + ", written and freed" + counted);
  } else {
    r.not_applied.push_back(what + ": not kept as free heap" + counted +
                            (after.system_bytes == 0 ? "; a sanitizer's allocator answers mallinfo2" : ""));
  }
}

DmaLatencyHold hold_dma_latency(RealtimeReport& r, std::int64_t& read_back) {
  const std::string what = std::string(kWho) + "/dev/cpu_dma_latency 0 us";
  // NOLINTNEXTLINE(cppcoreguidelines-pro-type-vararg): open(2) is variadic
  const int fd = open("/dev/cpu_dma_latency", O_RDWR | O_CLOEXEC);
  if (fd < 0) {
    r.not_applied.push_back(what + ": " + errno_text(errno));
    return {};
  }
  DmaLatencyHold hold(fd);
  const std::int32_t zero = 0;
  if (write(fd, &zero, sizeof zero) != static_cast<ssize_t>(sizeof zero)) {
    r.not_applied.push_back(what + ": write: " + errno_text(errno));
    return {};
  }
  std::int32_t value = -1;
  if (pread(fd, &value, sizeof value, 0) == static_cast<ssize_t>(sizeof value)) read_back = value;
  if (read_back == 0) {
    r.applied.push_back(what + " (held open, reads back 0)");
  } else {
    r.not_applied.push_back(what + ": reads back " + std::to_string(read_back));
  }
  return hold;
}

}  // namespace

DmaLatencyHold::DmaLatencyHold(DmaLatencyHold&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}

DmaLatencyHold& DmaLatencyHold::operator=(DmaLatencyHold&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) (void)close(fd_);
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

DmaLatencyHold::~DmaLatencyHold() {
  if (fd_ >= 0) (void)close(fd_);  // the kernel drops the request with the last close
}

ProcessKernelView read_process_memory() {
  ProcessKernelView v;
  std::ifstream in("/proc/self/status");
  const std::string text = "\n" + std::string(std::istreambuf_iterator<char>(in), {});
  v.vm_lck_kib = status_kib(text, "VmLck:");
  v.vm_rss_kib = status_kib(text, "VmRSS:");
  return v;
}

HeapView read_heap() noexcept {
  const struct mallinfo2 m = mallinfo2();
  return {m.arena + m.hblkhd, m.uordblks + m.hblkhd, m.fordblks};
}

ProcessRealtimeResult apply_realtime_to_process(const ProcessRealtimeConfig& c) {
  ProcessRealtimeResult out;
  // malloc first: the arenas and the heap's behaviour before mlockall locks what exists.
  if (c.tune_malloc) tune_malloc(c.malloc_arenas, out.report);
  if (c.default_stack_bytes > 0) set_default_stack(c.default_stack_bytes, out.report, out.kernel.default_stack_bytes);
  if (c.lock_memory) lock_memory(out.report);
  // After mlockall: the reserve's pages are locked as they are written.
  if (c.tune_malloc && c.heap_reserve_bytes > 0) reserve_heap(c.heap_reserve_bytes, c.malloc_arenas, out.report);
  if (c.hold_dma_latency) out.dma_latency = hold_dma_latency(out.report, out.kernel.dma_latency_us);
  const ProcessKernelView m = read_process_memory();
  out.kernel.vm_lck_kib = m.vm_lck_kib;
  out.kernel.vm_rss_kib = m.vm_rss_kib;
  return out;
}

}  // namespace ehlc::rt
