// The checks of `ehlc doctor` (io/tools/doctor.h): each reads what the kernel says in the files under
// the root directory, or what the probe gathered, and says what it found and how to fix it.
// docs/deploy.md says why each matters.
#include "ehlc/io/tools/doctor.h"

#include <pthread.h>
#include <sched.h>
#include <sys/prctl.h>
#include <sys/resource.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <fstream>
#include <iomanip>
#include <ostream>
#include <sstream>
#include <system_error>
#include <thread>
#include <utility>

namespace ehlc::io::doctor {
namespace {

// CPU ids the parsers accept: more than any box this runs on, few enough to list.
constexpr int kMaxCpus = 8192;
// An idle state that takes longer than this to leave delays the fast thread's wake-up.
constexpr long kMaxIdleExitUs = 10;
// What the node maps beyond what this process maps (the same program with the same libraries):
// its threads' stacks and glibc's malloc arenas (64 MiB of address space each), which
// mlockall(MCL_FUTURE) counts as locked as they are mapped. Measured on the 2-core VM: the DDS
// controller node with --rt, 13 threads, had 806 MiB locked (VmLck) where this program maps 87.
constexpr std::uint64_t kNodeMarginBytes = std::uint64_t{1} << 30;
// Capability bits of /proc/self/status's CapEff (linux/capability.h).
constexpr int kCapIpcLock = 14;
constexpr int kCapSysNice = 23;
// IRQs listed by name in a WARN before "and N more".
constexpr std::size_t kIrqsListed = 8;

// ---- the machine's files under the root directory

class Tree {
 public:
  explicit Tree(std::filesystem::path root) : root_(std::move(root)) {}

  [[nodiscard]] std::filesystem::path at(std::string_view path) const {
    return root_ / std::filesystem::path(path).relative_path();
  }

  // The file's text without trailing whitespace; nullopt when it cannot be read.
  [[nodiscard]] std::optional<std::string> read(std::string_view path) const {
    std::ifstream in(at(path));
    if (!in) return std::nullopt;
    std::ostringstream s;
    s << in.rdbuf();
    std::string text = s.str();
    while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back())) != 0) text.pop_back();
    return text;
  }

  [[nodiscard]] bool exists(std::string_view path) const {
    std::error_code ec;
    return std::filesystem::exists(at(path), ec);
  }

  // The names in a directory, sorted; empty when it cannot be listed.
  [[nodiscard]] std::vector<std::string> entries(std::string_view dir) const {
    std::vector<std::string> names;
    std::error_code ec;
    for (std::filesystem::directory_iterator it(at(dir), ec), end; !ec && it != end; it.increment(ec)) {
      names.push_back(it->path().filename().string());
    }
    std::sort(names.begin(), names.end());
    return names;
  }

 private:
  std::filesystem::path root_;
};

// ---- small parsers and formatters

std::optional<long long> to_number(std::string_view s) {
  long long v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size()) return std::nullopt;
  return v;
}

std::vector<std::string_view> split(std::string_view s, char by) {
  std::vector<std::string_view> parts;
  for (std::size_t at = 0;;) {
    const std::size_t next = s.find(by, at);
    parts.push_back(s.substr(at, next == std::string_view::npos ? std::string_view::npos : next - at));
    if (next == std::string_view::npos) return parts;
    at = next + 1;
  }
}

bool contains(const std::vector<int>& cpus, int cpu) { return std::find(cpus.begin(), cpus.end(), cpu) != cpus.end(); }

// "0-1,3" for {0, 1, 3}; "none" for no CPU.
std::string cpu_list_text(const std::vector<int>& cpus) {
  std::string text;
  for (std::size_t i = 0; i < cpus.size();) {
    std::size_t j = i;
    while (j + 1 < cpus.size() && cpus[j + 1] == cpus[j] + 1) ++j;
    text += (text.empty() ? "" : ",") + std::to_string(cpus[i]) + (j > i ? "-" + std::to_string(cpus[j]) : "");
    i = j + 1;
  }
  return text.empty() ? "none" : text;
}

// A hexadecimal CPU mask as /proc writes it ("3", "00000000,00000003"), lowest CPU last.
std::optional<std::vector<int>> parse_cpu_mask(std::string_view text) {
  std::vector<int> cpus;
  int bit = 0;
  for (auto it = text.rbegin(); it != text.rend(); ++it) {
    if (*it == ',') continue;
    const int digit = std::isdigit(static_cast<unsigned char>(*it)) != 0 ? *it - '0'
                      : (*it >= 'a' && *it <= 'f')                       ? *it - 'a' + 10
                                                                         : -1;
    if (digit < 0 || bit >= kMaxCpus) return std::nullopt;
    for (int b = 0; b < 4; ++b) {
      if ((digit & (1 << b)) != 0) cpus.push_back(bit + b);
    }
    bit += 4;
  }
  std::sort(cpus.begin(), cpus.end());
  return cpus;
}

// The mask of `cpus` as /proc/irq/default_smp_affinity takes it ("1" for CPU 0).
std::string cpu_mask_text(const std::vector<int>& cpus) {
  std::vector<unsigned> nibbles;  // the lowest CPUs first
  for (int cpu : cpus) {
    const std::size_t nibble = static_cast<std::size_t>(cpu) / 4;
    if (nibbles.size() <= nibble) nibbles.resize(nibble + 1, 0);
    nibbles[nibble] |= 1U << (cpu % 4);
  }
  std::string text;
  for (auto it = nibbles.rbegin(); it != nibbles.rend(); ++it) text += "0123456789abcdef"[*it];
  return text.empty() ? "0" : text;
}

// A number field of /proc/self/status ("VmSize:  123 kB" gives 123); `hex` for the Cap* fields.
std::optional<std::uint64_t> status_field(const std::string& status, std::string_view key, bool hex = false) {
  std::istringstream lines(status);
  for (std::string line; std::getline(lines, line);) {
    if (line.compare(0, key.size(), key) != 0 || line.size() <= key.size() || line[key.size()] != ':') continue;
    std::istringstream value(line.substr(key.size() + 1));
    std::uint64_t v = 0;
    if (hex ? static_cast<bool>(value >> std::hex >> v) : static_cast<bool>(value >> v)) return v;
  }
  return std::nullopt;
}

std::string status_text(const std::string& status, std::string_view key) {
  std::istringstream lines(status);
  for (std::string line; std::getline(lines, line);) {
    if (line.compare(0, key.size(), key) == 0 && line.size() > key.size() && line[key.size()] == ':') {
      const std::size_t start = line.find_first_not_of(" \t", key.size() + 1);
      return start == std::string::npos ? std::string() : line.substr(start);
    }
  }
  return "unknown";
}

std::string mib_text(std::uint64_t bytes) { return std::to_string((bytes + (std::uint64_t{1} << 19)) >> 20) + " MiB"; }

std::string limit_text(const std::optional<std::uint64_t>& v, bool bytes) {
  if (!v) return "unlimited";
  return bytes ? mib_text(*v) : std::to_string(*v);
}

std::string error_text(int err) { return std::generic_category().message(err); }

std::string policy_name(int policy) {
  switch (policy) {
    case SCHED_OTHER: return "SCHED_OTHER";
    case SCHED_FIFO: return "SCHED_FIFO";
    case SCHED_RR: return "SCHED_RR";
    case SCHED_BATCH: return "SCHED_BATCH";
    case SCHED_IDLE: return "SCHED_IDLE";
    default: return "policy " + std::to_string(policy);
  }
}

std::string kernel_parameter_fix(const std::string& parameter) {
  return parameter + " on the kernel command line (GRUB_CMDLINE_LINUX in /etc/default/grub, update-grub, reboot)";
}

Item ok(std::string name, std::string found) { return {std::move(name), Status::kOk, std::move(found), {}}; }

Item warn(std::string name, std::string found, std::string fix) {
  return {std::move(name), Status::kWarn, std::move(found), std::move(fix)};
}

Item fail(std::string name, std::string found, std::string fix) {
  return {std::move(name), Status::kFail, std::move(found), std::move(fix)};
}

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

Machine machine_of(const std::filesystem::path& root, const Layout& layout, const ProcessFacts& facts) {
  Machine m{Tree(root), layout, facts, {}, {}, {}};
  std::istringstream words(m.tree.read("/proc/cmdline").value_or(""));
  for (std::string w; words >> w && w != "--";) m.cmdline.push_back(w);
  const std::optional<std::string> online = m.tree.read("/sys/devices/system/cpu/online");
  if (online) m.online = parse_cpu_list(*online, kMaxCpus - 1).value_or(std::vector<int>{});
  m.status = m.tree.read("/proc/self/status").value_or("");
  return m;
}

// ---- the kernel and the CPUs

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

std::optional<std::vector<int>> nohz_full_cpus(const Machine& m) {
  const std::optional<std::string> text = m.tree.read("/sys/devices/system/cpu/nohz_full");
  if (!text) return std::nullopt;
  return parse_cpu_list(*text == "(null)" ? "" : *text, m.last_cpu()).value_or(std::vector<int>{});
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

// ---- interrupts

struct Irq {
  int number = 0;
  std::vector<int> allowed;
  std::optional<std::vector<int>> effective;
  std::string names;  ///< the handlers' names: the subfolders of /proc/irq/N
};

std::vector<Irq> irqs_of(const Machine& m) {
  std::vector<Irq> irqs;
  for (const std::string& entry : m.tree.entries("/proc/irq")) {
    const std::optional<long long> number = to_number(entry);
    const std::string dir = "/proc/irq/" + entry;
    const std::optional<std::string> allowed = m.tree.read(dir + "/smp_affinity_list");
    if (!number || !allowed) continue;
    Irq q;
    q.number = static_cast<int>(*number);
    q.allowed = parse_cpu_list(*allowed, m.last_cpu()).value_or(std::vector<int>{});
    if (const std::optional<std::string> e = m.tree.read(dir + "/effective_affinity_list")) {
      q.effective = parse_cpu_list(*e, m.last_cpu());
    }
    const std::filesystem::path folder = m.tree.at(dir);
    for (const std::string& sub : m.tree.entries(dir)) {
      std::error_code ec;
      if (!std::filesystem::is_directory(folder / sub, ec)) continue;
      if (!q.names.empty()) q.names += ",";
      q.names += sub;
    }
    irqs.push_back(std::move(q));
  }
  std::sort(irqs.begin(), irqs.end(), [](const Irq& a, const Irq& b) { return a.number < b.number; });
  return irqs;
}

bool irqbalance_runs(const Machine& m) {
  for (const std::string& entry : m.tree.entries("/proc")) {
    if (to_number(entry) && m.tree.read("/proc/" + entry + "/comm") == "irqbalance") return true;
  }
  return false;
}

Item check_irqs(const Machine& m) {
  const std::string name = "IRQ affinity";
  const std::vector<Irq> irqs = irqs_of(m);
  if (irqs.empty()) return warn(name, "no /proc/irq/*/smp_affinity_list readable", "run ehlc doctor as root");
  std::vector<std::string> on_fast;
  for (const Irq& q : irqs) {
    if (!contains(q.allowed, m.layout.fast_cpu)) continue;
    const bool now = q.effective && contains(*q.effective, m.layout.fast_cpu);
    on_fast.push_back(std::to_string(q.number) + (q.names.empty() ? "" : " " + q.names) + (now ? " (there now)" : ""));
  }
  const std::string balance = irqbalance_runs(m) ? "; irqbalance runs" : "";
  const std::string total = std::to_string(irqs.size()) + " IRQs";
  if (on_fast.empty()) return ok(name, "none of the " + total + " may run on CPU " + m.fast() + balance);
  std::string found = std::to_string(on_fast.size()) + " of the " + total + " may run on CPU " + m.fast() + ":";
  for (std::size_t i = 0; i < on_fast.size() && i < kIrqsListed; ++i) found += (i == 0 ? " " : ", ") + on_fast[i];
  if (on_fast.size() > kIrqsListed) found += ", and " + std::to_string(on_fast.size() - kIrqsListed) + " more";
  const std::string rest = cpu_list_text(m.others());
  return warn(
      name, found + balance,
      kernel_parameter_fix("irqaffinity=" + rest) + "; for those set up already: echo " + rest +
          " > /proc/irq/N/smp_affinity_list for each" +
          (balance.empty() ? "" : ", and IRQBALANCE_BANNED_CPULIST=" + m.fast() + " in /etc/default/irqbalance"));
}

Item check_default_irq_affinity(const Machine& m) {
  const std::string name = "default IRQ affinity";
  const std::optional<std::string> mask = m.tree.read("/proc/irq/default_smp_affinity");
  const std::optional<std::vector<int>> cpus = mask ? parse_cpu_mask(*mask) : std::nullopt;
  if (!cpus) return warn(name, "cannot read /proc/irq/default_smp_affinity", "run ehlc doctor as root");
  const std::string found = "/proc/irq/default_smp_affinity = " + *mask + " (CPUs " + cpu_list_text(*cpus) + ")";
  if (!contains(*cpus, m.layout.fast_cpu)) return ok(name, found);
  const std::string rest = cpu_list_text(m.others());
  return warn(name, found + ": IRQs set up from now on may run on CPU " + m.fast(),
              "echo " + cpu_mask_text(m.others()) + " > /proc/irq/default_smp_affinity (until the next boot), and " +
                  kernel_parameter_fix("irqaffinity=" + rest));
}

// ---- the process's limits and what the kernel lets a thread do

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

// ---- memory and timers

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

}  // namespace

std::string_view status_name(Status s) {
  switch (s) {
    case Status::kOk: return "OK";
    case Status::kWarn: return "WARN";
    case Status::kFail: return "FAIL";
  }
  return "?";
}

int Report::count(Status s) const {
  return static_cast<int>(std::count_if(items.begin(), items.end(), [s](const Item& i) { return i.status == s; }));
}

std::optional<std::vector<int>> parse_cpu_list(std::string_view text, int last_cpu) {
  std::vector<int> cpus;
  if (text.empty()) return cpus;
  if (text == "all") text = "0-N";
  const auto cpu = [last_cpu](std::string_view s) -> std::optional<long long> {
    return s == "N" ? std::optional<long long>(last_cpu) : to_number(s);
  };
  for (std::string_view group : split(text, ',')) {
    const std::size_t colon = group.find(':');
    const std::string_view range = group.substr(0, colon);
    long long used = 1;
    long long size = 1;
    if (colon != std::string_view::npos) {  // "a-b:used/size": the first `used` of every `size`
      const std::vector<std::string_view> stride = split(group.substr(colon + 1), '/');
      if (stride.size() != 2) return std::nullopt;
      used = to_number(stride[0]).value_or(0);
      size = to_number(stride[1]).value_or(0);
      if (used < 1 || size < used) return std::nullopt;
    }
    const std::size_t dash = range.find('-');
    const std::optional<long long> first = cpu(range.substr(0, dash));
    const std::optional<long long> last = dash == std::string_view::npos ? first : cpu(range.substr(dash + 1));
    if (!first || !last || *first < 0 || *last < *first || *last >= kMaxCpus) return std::nullopt;
    for (long long start = *first; start <= *last; start += size) {
      for (long long c = start; c < start + used && c <= *last; ++c) cpus.push_back(static_cast<int>(c));
    }
  }
  std::sort(cpus.begin(), cpus.end());
  cpus.erase(std::unique(cpus.begin(), cpus.end()), cpus.end());
  return cpus;
}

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

Report inspect(const std::filesystem::path& root, const Layout& layout, const ProcessFacts& facts) {
  const Machine m = machine_of(root, layout, facts);
  using Check = Item (*)(const Machine&);
  constexpr Check kChecks[] = {check_kernel,      check_cpus,         check_isolcpus,
                               check_nohz_full,   check_rcu_nocbs,    check_governor,
                               check_cstates,     check_irqs,         check_default_irq_affinity,
                               check_rtprio,      check_memlock,      check_fifo,
                               check_affinity,    check_thp,          check_swap,
                               check_timer_slack, check_rt_throttling};
  Report r;
  for (const Check c : kChecks) r.items.push_back(c(m));
  return r;
}

void print_table(const Report& report, std::ostream& out) {
  std::size_t width = 0;
  for (const Item& i : report.items) width = std::max(width, i.name.size());
  for (const Item& i : report.items) {
    out << std::left << std::setw(5) << status_name(i.status) << " " << std::setw(static_cast<int>(width)) << i.name
        << std::right << "  " << i.found << "\n";
    if (!i.fix.empty()) out << "      fix: " << i.fix << "\n";
  }
  out << "doctor: " << report.count(Status::kOk) << " OK, " << report.count(Status::kWarn) << " WARN, "
      << report.count(Status::kFail) << " FAIL\n";
}

nlohmann::ordered_json to_json(const Report& report, const Layout& layout) {
  nlohmann::ordered_json items = nlohmann::ordered_json::array();
  for (const Item& i : report.items) {
    items.push_back(
        {{"name", i.name}, {"status", std::string(status_name(i.status))}, {"found", i.found}, {"fix", i.fix}});
  }
  return {{"fast_cpu", layout.fast_cpu},
          {"items", items},
          {"summary",
           {{"ok", report.count(Status::kOk)},
            {"warn", report.count(Status::kWarn)},
            {"fail", report.count(Status::kFail)}}}};
}

}  // namespace ehlc::io::doctor
