// The checks of memory and timers (doctor_machine.h): transparent hugepages, swap, the timer
// slack and the kernel's throttling of real-time threads.
#include "doctor_machine.h"

#include <cstdint>
#include <optional>
#include <sstream>
#include <string>

namespace ehlc::io::doctor::detail {

Item check_thp(const Machine& m) {
  const std::string name = "transparent hugepages";
  const std::optional<std::string> text = m.tree.read("/sys/kernel/mm/transparent_hugepage/enabled");
  if (!text) return ok(name, "not built in (no /sys/kernel/mm/transparent_hugepage)");
  const std::size_t open = text->find('[');
  const std::size_t close = text->find(']', open);
  const std::string mode =
      open == std::string::npos || close == std::string::npos ? *text : text->substr(open + 1, close - open - 1);
  const std::string found = "enabled = [" + mode + "]";
  if (mode != "always") return ok(name, found);
  return warn(name, found + ": khugepaged collapses pages under the node, and a page fault may wait for compaction",
              kernel_parameter_fix("transparent_hugepage=madvise") +
                  " (until the next boot: echo madvise > /sys/kernel/mm/transparent_hugepage/enabled)");
}

Item check_swap(const Machine& m) {
  const std::string name = "swap";
  const std::optional<std::string> text = m.tree.read("/proc/swaps");
  if (!text) return ok(name, "no /proc/swaps (a kernel without swap)");
  std::istringstream lines(*text);
  std::string line;
  std::getline(lines, line);  // the header
  int areas = 0;
  std::uint64_t kib = 0;
  for (; std::getline(lines, line);) {
    std::istringstream fields(line);
    std::string file, type;
    std::uint64_t size = 0;
    if (fields >> file >> type >> size) {
      ++areas;
      kib += size;
    }
  }
  if (areas == 0) return ok(name, "none");
  return warn(name,
              std::to_string(areas) + " area" + (areas == 1 ? "" : "s") + ", " + mib_text(kib * 1024) +
                  ": mlockall keeps the node's pages in memory, not those of the other processes",
              "swapoff -a and the swap lines out of /etc/fstab; or keep it, the node itself locked (RLIMIT_MEMLOCK)");
}

Item check_timer_slack(const Machine& m) {
  const std::string name = "timer slack";
  const ThreadProbe& p = m.facts.probe;
  std::string found = "this thread: " + std::to_string(m.facts.timer_slack_ns) + " ns";
  if (p.fifo_slack_ns >= 0) found += "; a SCHED_FIFO thread: " + std::to_string(p.fifo_slack_ns) + " ns";
  if (m.fifo_took()) return ok(name, found + " (the kernel does not add slack to a real-time thread's sleep)");
  if (m.facts.timer_slack_ns >= 0 && m.facts.timer_slack_ns <= 1000) return ok(name, found);
  return warn(name, found + ": without SCHED_FIFO the fast thread wakes up that much late",
              "SCHED_FIFO for the fast thread (the items above): the runtime does not set its slack");
}

Item check_rt_throttling(const Machine& m) {
  const std::string name = "RT throttling";
  const std::optional<std::string> runtime = m.tree.read("/proc/sys/kernel/sched_rt_runtime_us");
  const std::string period = m.tree.read("/proc/sys/kernel/sched_rt_period_us").value_or("?");
  const std::string fix = "sysctl -w kernel.sched_rt_runtime_us=-1, kept in /etc/sysctl.d/90-ehlc.conf";
  if (!runtime) return warn(name, "no /proc/sys/kernel/sched_rt_runtime_us", fix);
  if (*runtime == "-1") return ok(name, "sched_rt_runtime_us = -1: real-time threads are never throttled");
  return warn(name,
              "sched_rt_runtime_us = " + *runtime + " of sched_rt_period_us = " + period +
                  ": real-time threads are held off for the rest of a period once they have run that long in it",
              fix);
}

}  // namespace ehlc::io::doctor::detail
