// The process's real-time setup (rt/process_setup.h) and the thread's (realtime_setup.h),
// applied in a forked child so that this test process keeps its memory, stacks and scheduling:
// the report must say what the kernel says (/proc/self/status VmLck, sched_getscheduler,
// pthread_getattr_default_np, /dev/cpu_dma_latency).
#include "ehlc/rt/process_setup.h"

#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include "ehlc/rt/realtime_setup.h"

namespace ehlc::rt {
namespace {

bool has_line(const std::vector<std::string>& lines, const std::string& part) {
  for (const std::string& l : lines) {
    if (l.find(part) != std::string::npos) return true;
  }
  return false;
}

// What the child found wrong, one line each; empty: the report and the kernel agree.
std::string check_in_child() {
  std::string wrong;
  const ProcessRealtimeResult p = apply_realtime_to_process(ProcessRealtimeConfig{});
  const ProcessKernelView m = read_process_memory();
  const bool locked = has_line(p.report.applied, "mlockall");
#if !defined(EHLC_SANITIZED)
  if (locked != (m.vm_lck_kib > 0))
    wrong += "mlockall reported " + std::to_string(locked) + ", VmLck " + std::to_string(m.vm_lck_kib) + " kB\n";
#else
  (void)locked;
#endif
  if (m.vm_lck_kib <= 0 && !has_line(p.report.not_applied, "mlockall")) wrong += "VmLck 0 and no NOT applied line\n";
  pthread_attr_t attr;
  std::size_t stack = 0;
  if (pthread_getattr_default_np(&attr) == 0) {
    (void)pthread_attr_getstacksize(&attr, &stack);
    (void)pthread_attr_destroy(&attr);
  }
  if (has_line(p.report.applied, "default thread stack 512 KiB") != (stack == std::size_t{512} * 1024)) {
    wrong += "default stack reads " + std::to_string(stack) + "\n";
  }
  if (has_line(p.report.applied, "cpu_dma_latency") != (p.dma_latency.held() && p.kernel.dma_latency_us == 0)) {
    wrong += "cpu_dma_latency report and read-back disagree\n";
  }
  // The heap reserve: reported applied exactly when malloc counts it as free heap.
  const ProcessRealtimeConfig defaults;
  const HeapView heap = read_heap();
  const bool reserved = has_line(p.report.applied, "heap reserve");
  const std::size_t wanted = defaults.heap_reserve_bytes * static_cast<std::size_t>(defaults.malloc_arenas);
  if (reserved != (heap.free_bytes >= wanted)) {
    wrong += "heap reserve reported " + std::to_string(reserved) + ", free heap " + std::to_string(heap.free_bytes) +
             " bytes\n";
  }
#if !defined(EHLC_SANITIZED)
  if (!reserved) wrong += "the heap reserve was not applied\n";
#endif
  ThreadRealtimeConfig t;
  t.enabled = true;
  t.cpu = 0;
  t.prefault_stack_bytes = 0;
  const RealtimeReport r = apply_realtime_to_this_thread(t, "child");
  if (has_line(r.applied, "SCHED_FIFO") != (sched_getscheduler(0) == SCHED_FIFO)) {
    wrong += "SCHED_FIFO reported " + std::to_string(has_line(r.applied, "SCHED_FIFO")) + ", policy " +
             std::to_string(sched_getscheduler(0)) + "\n";
  }
  cpu_set_t cpus;
  CPU_ZERO(&cpus);
  const bool pinned = sched_getaffinity(0, sizeof cpus, &cpus) == 0 && CPU_COUNT(&cpus) == 1 && CPU_ISSET(0, &cpus);
  if (has_line(r.applied, "pinned to CPU 0") != pinned) wrong += "affinity report and mask disagree\n";
  std::printf("    child: VmLck %lld kB, VmRSS %lld kB, policy %d\n%s%s", static_cast<long long>(m.vm_lck_kib),
              static_cast<long long>(m.vm_rss_kib), sched_getscheduler(0), p.report.summary().c_str(),
              r.summary().c_str());
  std::fflush(stdout);
  return wrong;
}

// Without privileges: no memlock or rtprio allowance and, for root, the user nobody (which
// drops the effective capabilities). Returns what went wrong dropping them.
std::string drop_privileges() {
  const rlimit none{0, 0};
  if (setrlimit(RLIMIT_MEMLOCK, &none) != 0 || setrlimit(RLIMIT_RTPRIO, &none) != 0) return "setrlimit failed\n";
  if (getuid() == 0 && (setgid(65534) != 0 || setuid(65534) != 0)) return "setuid(nobody) failed\n";
  return "";
}

// Runs `check` in a forked child; what it found wrong, empty when all is as it should be.
std::string run_in_child(bool unprivileged, const std::function<std::string()>& check = check_in_child) {
  std::array<int, 2> fds{};
  if (pipe(fds.data()) != 0) return "pipe failed";
  std::fflush(stdout);
  const pid_t child = fork();
  if (child < 0) return "fork failed";
  if (child == 0) {
    (void)close(fds[0]);
    std::string wrong = unprivileged ? drop_privileges() : "";
    if (wrong.empty()) wrong = check();
    if (unprivileged && sched_getscheduler(0) == SCHED_FIFO) wrong += "SCHED_FIFO granted without privileges\n";
    (void)!write(fds[1], wrong.data(), wrong.size());
    _exit(0);
  }
  (void)close(fds[1]);
  std::string wrong;
  std::array<char, 512> buf{};
  for (ssize_t n = 0; (n = read(fds[0], buf.data(), buf.size())) > 0;)
    wrong.append(buf.data(), static_cast<std::size_t>(n));
  (void)close(fds[0]);
  int status = 0;
  if (waitpid(child, &status, 0) != child || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
    wrong += "the child failed";
  return wrong;
}

TEST(ProcessSetup, TheReportMatchesTheKernelInAForkedChild) {
#if defined(EHLC_SANITIZED)
  std::printf(
      "    sanitized build: mlockall returns 0 and locks nothing under ASan and TSan; its report is "
      "checked only against VmLck 0\n");
#endif
  EXPECT_EQ(run_in_child(false), "");
}

TEST(ProcessSetup, TheRefusalsMatchTheKernelWithoutPrivileges) { EXPECT_EQ(run_in_child(true), ""); }

// How much VmRSS grows when a thread started after the setup allocates and writes 1 MiB (as
// Cyclone DDS's receive thread takes a receive buffer), with a heap reserve of `reserve`
// bytes; "" and the growth in KiB through `grown_kib`, or what went wrong.
std::string rss_growth_of_a_late_megabyte(std::size_t reserve, long long& grown_kib) {
  ProcessRealtimeConfig c;
  c.heap_reserve_bytes = reserve;
  c.hold_dma_latency = false;
  const ProcessRealtimeResult p = apply_realtime_to_process(c);
  std::string wrong;
  std::thread late([&grown_kib, &wrong] {
    const std::int64_t before = read_process_memory().vm_rss_kib;
    auto block = std::make_unique_for_overwrite<char[]>(std::size_t{1024} * 1024);
    volatile char* const bytes = block.get();
    for (std::size_t i = 0; i < std::size_t{1024} * 1024; i += 4096) bytes[i] = 1;
    const std::int64_t after = read_process_memory().vm_rss_kib;
    if (before < 0 || after < 0) wrong = "VmRSS not read\n";
    grown_kib = after - before;
  });
  late.join();
  std::printf("    reserve %zu KiB: VmRSS grew %lld KiB for the late thread's 1 MiB\n%s", reserve / 1024, grown_kib,
              p.report.summary().c_str());
  std::fflush(stdout);
  return wrong;
}

// The reserve is why a megabyte allocated mid-run does not grow RSS; without one, it does
// (the check is that the test could fail).
TEST(ProcessSetup, AMegabyteAllocatedByALaterThreadComesFromTheHeapReserve) {
#if defined(EHLC_SANITIZED)
  GTEST_SKIP() << "sanitizer builds replace the allocator: no arena, no reserve";
#endif
  const std::string with = run_in_child(false, [] {
    long long grown = -1;
    std::string wrong = rss_growth_of_a_late_megabyte(ProcessRealtimeConfig{}.heap_reserve_bytes, grown);
    if (grown > 128) wrong += "with the reserve, VmRSS grew " + std::to_string(grown) + " KiB\n";
    return wrong;
  });
  EXPECT_EQ(with, "");
  const std::string without = run_in_child(false, [] {
    long long grown = -1;
    std::string wrong = rss_growth_of_a_late_megabyte(0, grown);
    if (grown < 512) wrong += "without a reserve, VmRSS grew only " + std::to_string(grown) + " KiB\n";
    return wrong;
  });
  EXPECT_EQ(without, "");
}

}  // namespace
}  // namespace ehlc::rt
