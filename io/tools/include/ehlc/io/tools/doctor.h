// `ehlc doctor`: a read-only preflight of the machine the controller node is to run on in real
// time (a 2-core PREEMPT_RT box: the fast thread alone on CPU 1 at SCHED_FIFO 80, the DDS I/O
// thread at SCHED_FIFO 70 on CPU 0, everything else on CPU 0). Each item says OK, WARN or FAIL,
// what was found and how to fix it (docs/deploy.md explains each).
//
// What the checks read comes from two places, both injectable for the tests: files under a
// root directory (/proc, /sys and /dev of the machine, or a fake tree), and the facts that only
// system calls give (the process's limits, its timer slack, and a short-lived thread that tries
// SCHED_FIFO and the fast CPU), gathered by probe_this_process(). Nothing is changed: the probe
// thread changes only itself, and ends.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace ehlc::io::doctor {

enum class Status { kOk, kWarn, kFail };

/// "OK", "WARN" or "FAIL".
std::string_view status_name(Status s);

/// One checked item: what was found, and for WARN and FAIL the fix (a command, a kernel
/// command-line parameter, a limits or systemd setting).
struct Item {
  std::string name;
  Status status = Status::kOk;
  std::string found;
  std::string fix;  ///< empty for OK
};

/// The placement the runtime applies (rt/config.cpp, nodes/controller_node.h), which the checks hold
/// the machine to.
struct Layout {
  int expected_cpus = 2;
  int fast_cpu = 1;        ///< the fast thread's CPU, to be isolated
  int fast_priority = 80;  ///< the fast thread's SCHED_FIFO priority
  int io_priority = 70;    ///< the DDS I/O thread's, on the other CPUs
};

/// A resource limit's soft and hard values; nullopt is RLIM_INFINITY.
struct Limit {
  std::optional<std::uint64_t> soft;
  std::optional<std::uint64_t> hard;
};

/// What a short-lived thread saw when it asked for SCHED_FIFO at the fast priority and for the
/// fast CPU: the calls' results, and the kernel's view afterwards.
struct ThreadProbe {
  int fifo_error = 0;               ///< pthread_setschedparam(SCHED_FIFO)'s result (an errno value)
  int policy_seen = -1;             ///< sched_getscheduler() afterwards (SCHED_OTHER, SCHED_FIFO, ...)
  int priority_seen = 0;            ///< sched_getparam()'s priority afterwards
  std::int64_t fifo_slack_ns = -1;  ///< PR_GET_TIMERSLACK while SCHED_FIFO; -1: not reached
  int affinity_error = 0;           ///< pthread_setaffinity_np(the fast CPU)'s result
  std::vector<int> cpus_seen;       ///< sched_getaffinity() afterwards
};

/// The facts the checks take from system calls rather than files.
struct ProcessFacts {
  Limit rtprio;                      ///< RLIMIT_RTPRIO
  Limit memlock_bytes;               ///< RLIMIT_MEMLOCK
  std::int64_t timer_slack_ns = -1;  ///< PR_GET_TIMERSLACK of the calling thread
  ThreadProbe probe;
};

/// Reads the limits and the timer slack, and runs the probe thread (SCHED_FIFO at
/// layout.fast_priority, then back to SCHED_OTHER; pinned to layout.fast_cpu), joined before
/// it returns.
ProcessFacts probe_this_process(const Layout& layout);

struct Report {
  std::vector<Item> items;
  [[nodiscard]] int count(Status s) const;
};

/// Every check, in the order of docs/deploy.md, reading the machine's files under `root` ("/"
/// for this machine; a fake tree holds proc/, sys/ and dev/ the same way).
Report inspect(const std::filesystem::path& root, const Layout& layout, const ProcessFacts& facts);

/// One line per item (status, name, what was found), the fix indented below each WARN and
/// FAIL, then "doctor: N OK, N WARN, N FAIL".
void print_table(const Report& report, std::ostream& out);

/// {"fast_cpu", "items": [{name, status, found, fix}], "summary": {"ok", "warn", "fail"}}, in
/// that order.
nlohmann::ordered_json to_json(const Report& report, const Layout& layout);

/// A kernel CPU list ("0-2,5", "1-7:2/4" for the first 2 of every 4, "all", "N" for the last
/// CPU), as the kernel command line and /sys write them; `last_cpu` is what "all" and "N" mean.
/// nullopt when it is not one.
std::optional<std::vector<int>> parse_cpu_list(std::string_view text, int last_cpu);

}  // namespace ehlc::io::doctor
