// The checks of the kernel and the CPUs (doctor_machine.h): a PREEMPT_RT kernel, the CPUs
// online, the fast CPU isolated, tickless and without RCU callbacks, its frequency governor and
// its idle states.
#include "doctor_machine.h"

#include <optional>
#include <string>
#include <vector>

namespace ehlc::io::doctor::detail {
namespace {

// An idle state that takes longer than this to leave delays the fast thread's wake-up.
constexpr long kMaxIdleExitUs = 10;

// isolcpus= takes flags before its list ("managed_irq,domain,1").
std::string isolcpus_list(const std::string& value) {
  std::string list;
  for (std::string_view part : split(value, ',')) {
    if (part == "nohz" || part == "domain" || part == "managed_irq") continue;
    list += (list.empty() ? "" : ",") + std::string(part);
  }
  return list;
}

std::string parameter_text(const Machine& m, const std::string& key) {
  const std::optional<std::string> value = m.parameter(key);
  return value ? key + "=" + *value + " on the command line" : "no " + key + "= on the command line";
}

std::optional<std::vector<int>> nohz_full_cpus(const Machine& m) {
  const std::optional<std::string> text = m.tree.read("/sys/devices/system/cpu/nohz_full");
  if (!text) return std::nullopt;
  return parse_cpu_list(*text == "(null)" ? "" : *text, m.last_cpu()).value_or(std::vector<int>{});
}

struct IdleState {
  std::string dir;  ///< /sys/devices/system/cpu/cpuN/cpuidle/stateK
  std::string name;
  long latency_us = 0;
  bool disabled = false;
};

std::vector<IdleState> idle_states(const Machine& m) {
  std::vector<IdleState> states;
  const std::string dir = m.cpu_dir() + "/cpuidle/";
  for (const std::string& entry : m.tree.entries(dir)) {
    if (entry.rfind("state", 0) != 0) continue;
    IdleState s;
    s.dir = dir + entry;
    s.name = m.tree.read(s.dir + "/name").value_or(entry);
    s.latency_us = static_cast<long>(to_number(m.tree.read(s.dir + "/latency").value_or("0")).value_or(0));
    s.disabled = m.tree.read(s.dir + "/disable") == "1";
    states.push_back(std::move(s));
  }
  return states;
}

}  // namespace

Item check_kernel(const Machine& m) {
  const std::string name = "PREEMPT_RT kernel";
  const std::optional<std::string> realtime = m.tree.read("/sys/kernel/realtime");
  const std::string version = m.tree.read("/proc/sys/kernel/version").value_or("");
  const bool flagged = realtime == "1";
  const bool named = version.find("PREEMPT_RT") != std::string::npos;
  const std::string found = (realtime ? "/sys/kernel/realtime = " + *realtime : "no /sys/kernel/realtime") +
                            "; uname -v: " + (version.empty() ? "unknown" : version);
  const std::string fix =
      "boot a PREEMPT_RT kernel (Debian: apt install linux-image-rt-amd64, reboot into it; uname -v then says "
      "PREEMPT_RT)";
  // A mainline PREEMPT_RT kernel (6.12 and later) without the RT patch set may have no /sys/kernel/realtime.
  if (flagged || (named && !realtime)) return ok(name, found);
  if (named) return warn(name, found + " (the two disagree)", fix);
  return fail(name, found, fix);
}

Item check_cpus(const Machine& m) {
  const std::string name = "CPUs";
  if (m.online.empty())
    return fail(name, "cannot read /sys/devices/system/cpu/online", "run on Linux with /sys mounted");
  const std::string found = std::to_string(m.online.size()) + " online (" + cpu_list_text(m.online) + ")";
  if (!contains(m.online, m.layout.fast_cpu)) {
    return fail(name, found + ": the fast CPU " + m.fast() + " is not one of them",
                "--fast-cpu with an online CPU, or a machine with " + std::to_string(m.layout.expected_cpus) +
                    " cores (the fast thread alone on one, the rest on the others)");
  }
  if (static_cast<int>(m.online.size()) != m.layout.expected_cpus) {
    return warn(name,
                found + "; the layout is for " + std::to_string(m.layout.expected_cpus) + ": CPU " + m.fast() +
                    " for the fast thread, the others for the rest",
                "isolate CPU " + m.fast() + " alone (the items below) and leave the other CPUs to the rest");
  }
  return ok(name, found + "; CPU " + m.fast() + " for the fast thread, " + cpu_list_text(m.others()) + " for the rest");
}

Item check_isolcpus(const Machine& m) {
  const std::string name = "isolcpus";
  const std::optional<std::string> isolated = m.tree.read("/sys/devices/system/cpu/isolated");
  const std::optional<std::string> parameter = m.parameter("isolcpus");
  std::optional<std::vector<int>> cpus;  // the kernel's view first, the command line without it
  if (isolated) cpus = parse_cpu_list(*isolated, m.last_cpu());
  if (!isolated && parameter) cpus = parse_cpu_list(isolcpus_list(*parameter), m.last_cpu());
  const std::string found =
      "isolated CPUs: " + (isolated ? cpu_list_text(cpus.value_or(std::vector<int>{})) : "not exposed") + "; " +
      parameter_text(m, "isolcpus");
  if (cpus && contains(*cpus, m.layout.fast_cpu)) return ok(name, found);
  return warn(name, found + ": the scheduler may put other tasks on CPU " + m.fast(),
              kernel_parameter_fix("isolcpus=" + m.fast()));
}

Item check_nohz_full(const Machine& m) {
  const std::string name = "nohz_full";
  const std::optional<std::vector<int>> cpus = nohz_full_cpus(m);
  const std::string fix = kernel_parameter_fix("nohz_full=" + m.fast());
  if (!cpus) {
    return warn(name, "not exposed (a kernel without CONFIG_NO_HZ_FULL); " + parameter_text(m, "nohz_full"),
                "a kernel built with CONFIG_NO_HZ_FULL, and " + fix);
  }
  const std::string found = "tickless CPUs: " + cpu_list_text(*cpus) + "; " + parameter_text(m, "nohz_full");
  if (contains(*cpus, m.layout.fast_cpu)) return ok(name, found);
  return warn(name, found + ": the scheduler tick interrupts CPU " + m.fast() + " every jiffy", fix);
}

Item check_rcu_nocbs(const Machine& m) {
  const std::string name = "rcu_nocbs";
  const std::optional<std::string> parameter = m.parameter("rcu_nocbs");
  const std::optional<std::vector<int>> listed =
      parameter ? parse_cpu_list(*parameter, m.last_cpu()) : std::optional<std::vector<int>>();
  const std::string found = parameter_text(m, "rcu_nocbs");
  if (listed && contains(*listed, m.layout.fast_cpu)) return ok(name, found);
  const std::optional<std::vector<int>> nohz = nohz_full_cpus(m);
  if (nohz && contains(*nohz, m.layout.fast_cpu)) {
    return ok(name, found + "; nohz_full offloads CPU " + m.fast() + "'s RCU callbacks as well");
  }
  return warn(name, found + ": RCU callbacks may run on CPU " + m.fast(),
              kernel_parameter_fix("rcu_nocbs=" + m.fast()));
}

Item check_governor(const Machine& m) {
  const std::string name = "cpufreq governor";
  const std::string path = m.cpu_dir() + "/cpufreq/scaling_governor";
  const std::optional<std::string> governor = m.tree.read(path);
  const std::string fix = "cpupower -c " + m.fast() + " frequency-set -g performance (or echo performance > " + path +
                          "; at boot: cpufreq.default_governor=performance on the kernel command line)";
  if (!governor) {
    return warn(name, "not exposed (a VM?): no " + path,
                "on the target machine the performance governor: " + fix + ", and the firmware's power saving off");
  }
  const std::string found = "CPU " + m.fast() + ": " + *governor;
  if (*governor == "performance") return ok(name, found);
  return warn(name, found + ": the clock follows the load, and a tick's compute time with it", fix);
}

Item check_cstates(const Machine& m) {
  const std::string name = "C-states";
  const std::vector<IdleState> states = idle_states(m);
  const std::string dma =
      m.tree.exists("/dev/cpu_dma_latency") ? "/dev/cpu_dma_latency present" : "no /dev/cpu_dma_latency";
  if (states.empty()) {
    const std::string driver = m.tree.read("/sys/devices/system/cpu/cpuidle/current_driver").value_or("none");
    return warn(name, "not exposed for CPU " + m.fast() + " (cpuidle driver " + driver + "; a VM?); " + dma,
                "nothing here (a VM's idle latency is the host's); on the target machine, CPU " + m.fast() +
                    "'s states with an exit latency over " + std::to_string(kMaxIdleExitUs) + " us turned off");
  }
  std::string listed;
  std::string deep;
  for (const IdleState& s : states) {
    listed += (listed.empty() ? "" : ", ") + s.name + " " + std::to_string(s.latency_us) + " us" +
              (s.disabled ? " (off)" : "");
    if (!s.disabled && s.latency_us > kMaxIdleExitUs) deep += " " + s.dir + "/disable";
  }
  const std::string found = "CPU " + m.fast() + ": " + listed + "; " + dma;
  if (deep.empty()) return ok(name, found);
  return warn(
      name, found + ": a wake-up from a deep state takes its latency",
      "echo 1 | tee" + deep +
          " (at every boot), or intel_idle.max_cstate=1 processor.max_cstate=1 on the kernel "
          "command line, or a process that holds /dev/cpu_dma_latency open with 0 written (the runtime does not)");
}

}  // namespace ehlc::io::doctor::detail
