// The checks of the process's limits and of what the kernel lets a thread do
// (doctor_machine.h): RLIMIT_RTPRIO, RLIMIT_MEMLOCK, SCHED_FIFO and the fast CPU, the last two
// as the probe thread of probe_this_process found them.
#include "doctor_machine.h"

#include <pthread.h>
#include <sched.h>
#include <sys/prctl.h>
#include <sys/resource.h>

#include <algorithm>
#include <cstdint>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace ehlc::io::doctor::detail {
namespace {

// What the node maps beyond what this process maps (the same program with the same libraries):
// its threads' stacks and glibc's malloc arenas (64 MiB of address space each), which
// mlockall(MCL_FUTURE) counts as locked as they are mapped.
constexpr std::uint64_t kNodeMarginBytes = std::uint64_t{1} << 30;
// Capability bits of /proc/self/status's CapEff (linux/capability.h).
constexpr int kCapIpcLock = 14;
constexpr int kCapSysNice = 23;

}  // namespace

Item check_rtprio(const Machine& m) {
  const std::string name = "RLIMIT_RTPRIO";
  const Limit& l = m.facts.rtprio;
  const bool nice = m.has_capability(kCapSysNice);
  const std::string need = std::to_string(m.priority());
  const std::string found = "soft " + limit_text(l.soft, false) + ", hard " + limit_text(l.hard, false) +
                            "; CAP_SYS_NICE " + (nice ? "effective" : "not effective");
  if (nice || !l.soft || *l.soft >= static_cast<std::uint64_t>(m.priority())) return ok(name, found);
  const bool hard_allows = !l.hard || *l.hard >= static_cast<std::uint64_t>(m.priority());
  return fail(name, found + ": SCHED_FIFO " + need + " is refused",
              "LimitRTPRIO=" + need + " in the node's systemd unit ([Service]), or '<user> - rtprio " + need +
                  "' in /etc/security/limits.d/ehlc.conf (then log in again)" +
                  (hard_allows ? "; the hard limit allows it: ulimit -r " + need + " before starting" : ""));
}

Item check_memlock(const Machine& m) {
  const std::string name = "RLIMIT_MEMLOCK";
  const Limit& l = m.facts.memlock_bytes;
  const bool lock = m.has_capability(kCapIpcLock);
  const std::optional<std::uint64_t> size_kb = status_field(m.status, "VmSize");
  const std::optional<std::uint64_t> rss_kb = status_field(m.status, "VmRSS");
  std::string found = "soft " + limit_text(l.soft, true) + "; CAP_IPC_LOCK " + (lock ? "effective" : "not effective");
  if (size_kb)
    found +=
        "; this program maps " + mib_text(*size_kb * 1024) + " (" + mib_text(rss_kb.value_or(0) * 1024) + " resident)";
  const std::string fix =
      "LimitMEMLOCK=infinity in the node's systemd unit ([Service]), or '<user> - memlock unlimited' in "
      "/etc/security/limits.d/ehlc.conf (then log in again)";
  if (lock || !l.soft) return ok(name, found);
  if (!size_kb) return warn(name, found + "; no VmSize in /proc/self/status to compare with", fix);
  const std::uint64_t mapped = *size_kb * 1024;
  if (*l.soft < mapped) {
    return fail(name, found + ": mlockall(MCL_CURRENT) is refused when more is mapped than the limit", fix);
  }
  if (*l.soft < mapped + kNodeMarginBytes) {
    return warn(name,
                found + ": the node's threads need about " + mib_text(mapped + kNodeMarginBytes) +
                    " locked (their stacks and heaps, locked as they are mapped)",
                fix);
  }
  return ok(name, found);
}

Item check_fifo(const Machine& m) {
  const std::string name = "SCHED_FIFO";
  const ThreadProbe& p = m.facts.probe;
  const std::string found = "a thread asking for SCHED_FIFO " + std::to_string(m.priority()) + ": " +
                            (p.fifo_error == 0 ? "granted" : error_text(p.fifo_error)) + "; the kernel then reports " +
                            policy_name(p.policy_seen) + " " + std::to_string(p.priority_seen);
  if (m.fifo_took()) return ok(name, found);
  return fail(name, found,
              "RLIMIT_RTPRIO or CAP_SYS_NICE (above); in a container also --cap-add=SYS_NICE, and with cgroup v1's RT "
              "group scheduling a cpu.rt_runtime_us for the node's group");
}

Item check_affinity(const Machine& m) {
  const std::string name = "fast CPU affinity";
  const ThreadProbe& p = m.facts.probe;
  const std::string found = "a thread pinned to CPU " + m.fast() + ": " +
                            (p.affinity_error == 0 ? "granted" : error_text(p.affinity_error)) +
                            "; the kernel then reports CPUs " + cpu_list_text(p.cpus_seen);
  if (p.affinity_error == 0 && p.cpus_seen == std::vector<int>{m.layout.fast_cpu}) return ok(name, found);
  return fail(name, found + "; this process may use CPUs " + status_text(m.status, "Cpus_allowed_list"),
              "run the node where CPU " + m.fast() + " is in its cpuset (systemd AllowedCPUs=, docker --cpuset-cpus=)");
}

}  // namespace ehlc::io::doctor::detail

namespace ehlc::io::doctor {

ProcessFacts probe_this_process(const Layout& layout) {
  ProcessFacts f;
  const auto limit_of = [](const rlimit& r) {
    const auto value = [](rlim_t v) { return v == RLIM_INFINITY ? std::nullopt : std::optional<std::uint64_t>(v); };
    return Limit{value(r.rlim_cur), value(r.rlim_max)};
  };
  rlimit r{};
  if (getrlimit(RLIMIT_RTPRIO, &r) == 0) f.rtprio = limit_of(r);
  if (getrlimit(RLIMIT_MEMLOCK, &r) == 0) f.memlock_bytes = limit_of(r);
  f.timer_slack_ns = prctl(PR_GET_TIMERSLACK, 0UL, 0UL, 0UL, 0UL);
  // The thread only makes system calls: its findings are turned into text by this one.
  cpu_set_t seen{};
  ThreadProbe& p = f.probe;
  std::thread probe([&p, &seen, &layout] {
    sched_param want{};
    want.sched_priority = std::max(layout.fast_priority, layout.io_priority);
    p.fifo_error = pthread_setschedparam(pthread_self(), SCHED_FIFO, &want);
    p.policy_seen = sched_getscheduler(0);  // 0: the calling thread
    sched_param now{};
    if (sched_getparam(0, &now) == 0) p.priority_seen = now.sched_priority;
    if (p.policy_seen == SCHED_FIFO) p.fifo_slack_ns = prctl(PR_GET_TIMERSLACK, 0UL, 0UL, 0UL, 0UL);
    const sched_param normal{};
    (void)pthread_setschedparam(pthread_self(), SCHED_OTHER, &normal);
    cpu_set_t one{};
    CPU_ZERO(&one);
    if (layout.fast_cpu >= 0 && layout.fast_cpu < CPU_SETSIZE) CPU_SET(static_cast<unsigned>(layout.fast_cpu), &one);
    p.affinity_error = pthread_setaffinity_np(pthread_self(), sizeof one, &one);
    (void)sched_getaffinity(0, sizeof seen, &seen);
  });
  probe.join();
  for (int c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(static_cast<unsigned>(c), &seen)) p.cpus_seen.push_back(c);
  }
  return f;
}

}  // namespace ehlc::io::doctor
