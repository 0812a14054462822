// The checks of interrupts (doctor_machine.h): no IRQ may run on the fast CPU, now or when set
// up from now on.
#include "doctor_machine.h"

#include <algorithm>
#include <filesystem>
#include <optional>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

namespace ehlc::io::doctor::detail {
namespace {

// IRQs listed by name in a WARN before "and N more".
constexpr std::size_t kIrqsListed = 8;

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

}  // namespace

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

}  // namespace ehlc::io::doctor::detail
