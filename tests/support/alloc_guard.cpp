#include "alloc_guard.h"

#include <dlfcn.h>
#include <pthread.h>

#include <sys/prctl.h>
#include <time.h>

#include <array>
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <new>

namespace {
thread_local std::size_t t_heap_calls = 0;
thread_local std::size_t t_lock_calls = 0;
thread_local int t_active_guards = 0;
inline void count() noexcept {
  if (t_active_guards > 0) ++t_heap_calls;
}
// The lock-wait probe's slots: a name and its counts, written by whichever thread waited.
struct Slot {
  std::array<char, 16> name{};
  std::atomic<bool> on{false};
  std::atomic<std::size_t> count{0}, total_ns{0}, max_ns{0};
};
std::array<Slot, ehlc::test::LockWaitProbe::kSlots> g_slots;
std::atomic<bool> g_probe{false};

[[maybe_unused]] std::size_t monotonic_ns() noexcept {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<std::size_t>(t.tv_sec) * 1'000'000'000U + static_cast<std::size_t>(t.tv_nsec);
}

// The slot watching this thread's name, or -1.
[[maybe_unused]] int slot_of_this_thread() noexcept {
  std::array<char, 16> name{};
  if (prctl(PR_GET_NAME, name.data(), 0, 0, 0) != 0) return -1;
  for (std::size_t i = 0; i < g_slots.size(); ++i) {
    if (g_slots[i].on.load(std::memory_order_acquire) && std::strncmp(g_slots[i].name.data(), name.data(), 16) == 0) {
      return static_cast<int>(i);
    }
  }
  return -1;
}

[[maybe_unused]] void note_wait(int slot, std::size_t ns) noexcept {
  Slot& s = g_slots[static_cast<std::size_t>(slot)];
  s.count.fetch_add(1, std::memory_order_relaxed);
  s.total_ns.fetch_add(ns, std::memory_order_relaxed);
  std::size_t m = s.max_ns.load(std::memory_order_relaxed);
  while (ns > m && !s.max_ns.compare_exchange_weak(m, ns, std::memory_order_relaxed)) {
  }
}
}  // namespace

namespace ehlc::test {

void LockWaitProbe::watch(int slot, const char* name) noexcept {
  Slot& s = g_slots[static_cast<std::size_t>(slot)];
  s.on.store(false, std::memory_order_release);
  s.name = {};
  std::strncpy(s.name.data(), name, s.name.size() - 1);
  s.count.store(0, std::memory_order_relaxed);
  s.total_ns.store(0, std::memory_order_relaxed);
  s.max_ns.store(0, std::memory_order_relaxed);
  s.on.store(true, std::memory_order_release);
  g_probe.store(true, std::memory_order_release);
}

void LockWaitProbe::stop() noexcept {
  g_probe.store(false, std::memory_order_release);
  for (Slot& s : g_slots) s.on.store(false, std::memory_order_release);
}

LockWaits LockWaitProbe::read(int slot) noexcept {
  const Slot& s = g_slots[static_cast<std::size_t>(slot)];
  return {s.count.load(std::memory_order_relaxed), s.total_ns.load(std::memory_order_relaxed),
          s.max_ns.load(std::memory_order_relaxed)};
}

AllocationGuard::AllocationGuard() noexcept : start_(t_heap_calls), lock_start_(t_lock_calls) { ++t_active_guards; }
AllocationGuard::~AllocationGuard() { --t_active_guards; }
std::size_t AllocationGuard::calls() const noexcept { return t_heap_calls - start_; }
std::size_t AllocationGuard::lock_calls() const noexcept { return t_lock_calls - lock_start_; }

#if defined(EHLC_SANITIZED)
bool AllocationGuard::available() noexcept { return false; }
#else
bool AllocationGuard::available() noexcept { return true; }
#endif

}  // namespace ehlc::test

#if !defined(EHLC_SANITIZED)
// glibc's internal entry points, so the replacements below can forward to the real allocator.
extern "C" {
void* __libc_malloc(std::size_t);                 // NOLINT(bugprone-reserved-identifier): glibc's own name for it
void* __libc_calloc(std::size_t, std::size_t);    // NOLINT(bugprone-reserved-identifier): glibc's own name for it
void* __libc_realloc(void*, std::size_t);         // NOLINT(bugprone-reserved-identifier): glibc's own name for it
void* __libc_memalign(std::size_t, std::size_t);  // NOLINT(bugprone-reserved-identifier): glibc's own name for it
void __libc_free(void*);                          // NOLINT(bugprone-reserved-identifier): glibc's own name for it

void* malloc(std::size_t n) {
  count();
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t s) {
  count();
  return __libc_calloc(n, s);
}
void* realloc(void* p, std::size_t n) {
  count();
  return __libc_realloc(p, n);
}
void free(void* p) {
  if (p != nullptr) count();
  __libc_free(p);
}
void* aligned_alloc(std::size_t a, std::size_t n) {
  count();
  return __libc_memalign(a, n);
}
int posix_memalign(void** out, std::size_t a, std::size_t n) {
  count();
  void* p = __libc_memalign(a, n);
  if (p == nullptr) return 12;  // ENOMEM
  *out = p;
  return 0;
}
}

// Mutex locks, forwarded to libc's definitions, looked up once with dlsym (glibc's own
// locking inside dlsym does not go through these public symbols).
using MutexFn = int (*)(pthread_mutex_t*);
MutexFn resolve(const char* name) noexcept { return reinterpret_cast<MutexFn>(dlsym(RTLD_NEXT, name)); }
extern "C" int pthread_mutex_lock(pthread_mutex_t* m) {
  static std::atomic<MutexFn> real{nullptr};
  MutexFn f = real.load(std::memory_order_acquire);
  if (f == nullptr) {
    f = resolve("pthread_mutex_lock");
    real.store(f, std::memory_order_release);
  }
  if (t_active_guards > 0) ++t_lock_calls;
  if (g_probe.load(std::memory_order_relaxed)) {
    static std::atomic<MutexFn> try_lock{nullptr};
    MutexFn t = try_lock.load(std::memory_order_acquire);
    if (t == nullptr) {
      t = resolve("pthread_mutex_trylock");
      try_lock.store(t, std::memory_order_release);
    }
    if (t(m) == 0) return 0;  // free: no wait
    const int slot = slot_of_this_thread();
    if (slot >= 0) {
      const std::size_t t0 = monotonic_ns();
      const int rc = f(m);
      note_wait(slot, monotonic_ns() - t0);
      return rc;
    }
  }
  return f(m);
}
extern "C" int pthread_mutex_trylock(pthread_mutex_t* m) {
  static std::atomic<MutexFn> real{nullptr};
  MutexFn f = real.load(std::memory_order_acquire);
  if (f == nullptr) {
    f = resolve("pthread_mutex_trylock");
    real.store(f, std::memory_order_release);
  }
  if (t_active_guards > 0) ++t_lock_calls;
  return f(m);
}

// operator new/delete go through malloc/free above in libstdc++, but replace them too so the
// count does not depend on how the standard library is built.
void* operator new(std::size_t n) {
  count();
  if (void* p = __libc_malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, std::align_val_t a) {
  count();
  if (void* p = __libc_memalign(static_cast<std::size_t>(a), n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n, std::align_val_t a) { return operator new(n, a); }
void operator delete(void* p) noexcept {
  if (p != nullptr) count();
  __libc_free(p);
}
void operator delete[](void* p) noexcept { operator delete(p); }
void operator delete(void* p, std::size_t) noexcept { operator delete(p); }
void operator delete[](void* p, std::size_t) noexcept { operator delete(p); }
void operator delete(void* p, std::align_val_t) noexcept { operator delete(p); }
void operator delete[](void* p, std::align_val_t) noexcept { operator delete(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { operator delete(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { operator delete(p); }
#endif
