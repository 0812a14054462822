// Private to io/tools: what the checks of `ehlc doctor` (tools/doctor.h) share: the machine's
// files under the root directory, small parsers and formatters of what the kernel writes, the
// Machine every check reads, and the checks themselves, by family: the kernel and the CPUs
// (doctor_cpus.cpp), interrupts (doctor_irqs.cpp), the process's limits and what the kernel
// lets a thread do (doctor_process.cpp), memory and timers (doctor_memory.cpp).
#pragma once

#include <sched.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ehlc/io/tools/doctor.h"

namespace ehlc::io::doctor::detail {

// CPU ids the parsers accept: more than any box this runs on, few enough to list.
constexpr int kMaxCpus = 8192;

// ---- the machine's files under the root directory (doctor_machine.cpp)

class Tree {
 public:
  explicit Tree(std::filesystem::path root) : root_(std::move(root)) {}

  [[nodiscard]] std::filesystem::path at(std::string_view path) const {
    return root_ / std::filesystem::path(path).relative_path();
  }

  // The file's text without trailing whitespace; nullopt when it cannot be read.
  [[nodiscard]] std::optional<std::string> read(std::string_view path) const;
  [[nodiscard]] bool exists(std::string_view path) const;
  // The names in a directory, sorted; empty when it cannot be listed.
  [[nodiscard]] std::vector<std::string> entries(std::string_view dir) const;

 private:
  std::filesystem::path root_;
};

// ---- small parsers and formatters (doctor_machine.cpp)

std::optional<long long> to_number(std::string_view s);
std::vector<std::string_view> split(std::string_view s, char by);
bool contains(const std::vector<int>& cpus, int cpu);

// "0-1,3" for {0, 1, 3}; "none" for no CPU.
std::string cpu_list_text(const std::vector<int>& cpus);

// A hexadecimal CPU mask as /proc writes it ("3", "00000000,00000003"), lowest CPU last.
std::optional<std::vector<int>> parse_cpu_mask(std::string_view text);

// The mask of `cpus` as /proc/irq/default_smp_affinity takes it ("1" for CPU 0).
std::string cpu_mask_text(const std::vector<int>& cpus);

// A number field of /proc/self/status ("VmSize:  123 kB" gives 123); `hex` for the Cap* fields.
std::optional<std::uint64_t> status_field(const std::string& status, std::string_view key, bool hex = false);
std::string status_text(const std::string& status, std::string_view key);
std::string mib_text(std::uint64_t bytes);
std::string limit_text(const std::optional<std::uint64_t>& v, bool bytes);
std::string error_text(int err);
std::string policy_name(int policy);
std::string kernel_parameter_fix(const std::string& parameter);
Item ok(std::string name, std::string found);
Item warn(std::string name, std::string found, std::string fix);
Item fail(std::string name, std::string found, std::string fix);

// ---- what every check shares: the files, the layout, the probe, the kernel command line

struct Machine {
  Tree tree;
  Layout layout;
  ProcessFacts facts;
  std::vector<std::string> cmdline;  ///< the kernel's parameters (before "--": init's)
  std::vector<int> online;           ///< /sys/devices/system/cpu/online
  std::string status;                ///< /proc/self/status

  [[nodiscard]] std::string fast() const { return std::to_string(layout.fast_cpu); }
  [[nodiscard]] std::string cpu_dir() const { return "/sys/devices/system/cpu/cpu" + fast(); }
  [[nodiscard]] int last_cpu() const { return online.empty() ? layout.fast_cpu : online.back(); }
  [[nodiscard]] int priority() const { return std::max(layout.fast_priority, layout.io_priority); }

  // The online CPUs but the fast one: where the IRQs and everything else belong.
  [[nodiscard]] std::vector<int> others() const {
    std::vector<int> rest;
    for (int cpu : online) {
      if (cpu != layout.fast_cpu) rest.push_back(cpu);
    }
    return rest.empty() ? std::vector<int>{0} : rest;
  }

  // The value of the last `key=value` parameter ("" for a bare `key`); nullopt without one.
  [[nodiscard]] std::optional<std::string> parameter(std::string_view key) const {
    std::optional<std::string> value;
    for (const std::string& p : cmdline) {
      if (p == key) value = "";
      if (p.size() > key.size() && p.compare(0, key.size(), key) == 0 && p[key.size()] == '=') {
        value = p.substr(key.size() + 1);
      }
    }
    return value;
  }

  [[nodiscard]] bool has_capability(int bit) const {
    const std::optional<std::uint64_t> caps = status_field(status, "CapEff", true);
    return caps && ((*caps >> bit) & 1U) != 0;
  }

  [[nodiscard]] bool fifo_took() const {
    return facts.probe.policy_seen == SCHED_FIFO && facts.probe.priority_seen == priority();
  }
};

// The files every check reads, read once: the kernel command line, the CPUs online, this
// process's status.
Machine machine_of(const std::filesystem::path& root, const Layout& layout, const ProcessFacts& facts);

// ---- the checks, in the order of docs/deploy.md (inspect)

// the kernel and the CPUs (doctor_cpus.cpp)
Item check_kernel(const Machine& m);
Item check_cpus(const Machine& m);
Item check_isolcpus(const Machine& m);
Item check_nohz_full(const Machine& m);
Item check_rcu_nocbs(const Machine& m);
Item check_governor(const Machine& m);
Item check_cstates(const Machine& m);
// interrupts (doctor_irqs.cpp)
Item check_irqs(const Machine& m);
Item check_default_irq_affinity(const Machine& m);
// the process's limits and what the kernel lets a thread do (doctor_process.cpp)
Item check_rtprio(const Machine& m);
Item check_memlock(const Machine& m);
Item check_fifo(const Machine& m);
Item check_affinity(const Machine& m);
// memory and timers (doctor_memory.cpp)
Item check_thp(const Machine& m);
Item check_swap(const Machine& m);
Item check_timer_slack(const Machine& m);
Item check_rt_throttling(const Machine& m);

}  // namespace ehlc::io::doctor::detail
