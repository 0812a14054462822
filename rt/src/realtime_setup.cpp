#include "ehlc/rt/realtime_setup.h"

#include "ehlc/rt/process_setup.h"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <system_error>

namespace ehlc::rt {
namespace {

[[gnu::noinline]] void prefault_stack(std::size_t bytes) {
  // Touch the stack pages the thread will use so the first deep call does not page-fault.
  volatile unsigned char* buf = static_cast<volatile unsigned char*>(__builtin_alloca(bytes));
  for (std::size_t i = 0; i < bytes; i += 4096) buf[i] = 0;
}

}  // namespace

std::string RealtimeReport::summary() const {
  std::string s;
  for (const auto& a : applied) s += "applied: " + a + "\n";
  for (const auto& n : not_applied) s += "NOT applied: " + n + "\n";
  return s;
}

RealtimeReport apply_realtime_to_this_thread(const ThreadRealtimeConfig& c, const char* name) {
  RealtimeReport r;
  if (!c.enabled) {
    r.not_applied.push_back(std::string(name) + ": real-time settings off (normal scheduling)");
    return r;
  }
  const std::string who = std::string(name) + ": ";
  if (c.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
      r.not_applied.push_back(who + "mlockall: " + std::generic_category().message(errno) +
                              " (needs CAP_IPC_LOCK or a memlock limit)");
    } else if (read_process_memory().vm_lck_kib <= 0) {  // the kernel's count, not the return code
      r.not_applied.push_back(who + "mlockall returned 0 but VmLck is 0 kB (ASan and TSan make it a no-op)");
    } else {
      r.applied.push_back(who + "mlockall(MCL_CURRENT | MCL_FUTURE)");
    }
  }
  if (c.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<unsigned>(c.cpu), &set);
    const int err = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
    if (err == 0) {
      // The kernel's mask, not the return code: CPU c alone.
      cpu_set_t now;
      CPU_ZERO(&now);
      const bool read = sched_getaffinity(0, sizeof now, &now) == 0;
      if (read && CPU_EQUAL(&now, &set)) {
        r.applied.push_back(who + "pinned to CPU " + std::to_string(c.cpu) + " (sched_getaffinity)");
      } else {
        r.not_applied.push_back(who + "CPU affinity " + std::to_string(c.cpu) + ": the kernel's mask has " +
                                (read ? std::to_string(CPU_COUNT(&now)) + " CPUs" : "not been read"));
      }
    } else {
      r.not_applied.push_back(who + "CPU affinity " + std::to_string(c.cpu) + ": " +
                              std::generic_category().message(err));
    }
  }
  if (c.fifo) {
    sched_param param{};
    param.sched_priority = c.priority;
    const int err = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
    if (err == 0) {
      // The kernel's policy and priority for this thread (0: the caller), not the return code.
      sched_param now{};
      const int policy = sched_getscheduler(0);
      const bool read = sched_getparam(0, &now) == 0;
      if (policy == SCHED_FIFO && read && now.sched_priority == c.priority) {
        r.applied.push_back(who + "SCHED_FIFO priority " + std::to_string(c.priority) + " (sched_getscheduler)");
      } else {
        r.not_applied.push_back(who + "SCHED_FIFO priority " + std::to_string(c.priority) +
                                ": the kernel reports policy " + std::to_string(policy) + " priority " +
                                std::to_string(now.sched_priority));
      }
    } else {
      r.not_applied.push_back(who + "SCHED_FIFO priority " + std::to_string(c.priority) + ": " +
                              std::generic_category().message(err) +
                              (err == EPERM ? " (needs CAP_SYS_NICE or an rtprio limit)" : ""));
    }
  }
  if (c.prefault_stack_bytes > 0) {
    prefault_stack(c.prefault_stack_bytes);
    r.applied.push_back(who + "prefaulted " + std::to_string(c.prefault_stack_bytes / 1024) + " KiB of stack");
  }
  return r;
}

bool name_thread(std::thread& t, const char* name) noexcept {
  if (!t.joinable() || name == nullptr) return false;
  char cut[16] = {};  // the kernel's TASK_COMM_LEN, its terminator included
  std::size_t n = 0;
  while (n + 1 < sizeof cut && name[n] != '\0') {
    cut[n] = name[n];
    ++n;
  }
  return pthread_setname_np(t.native_handle(), cut) == 0;
}

}  // namespace ehlc::rt
