// The machine as the checks of `ehlc doctor` read it (doctor_machine.h): the parsers and
// formatters of what the kernel writes, and the Machine gathered once for every check.
#include "doctor_machine.h"

#include <sched.h>

#include <cctype>
#include <charconv>
#include <fstream>
#include <sstream>
#include <system_error>
#include <utility>

namespace ehlc::io::doctor::detail {

std::optional<std::string> Tree::read(std::string_view path) const {
  std::ifstream in(at(path));
  if (!in) return std::nullopt;
  std::ostringstream s;
  s << in.rdbuf();
  std::string text = s.str();
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back())) != 0) text.pop_back();
  return text;
}

bool Tree::exists(std::string_view path) const {
  std::error_code ec;
  return std::filesystem::exists(at(path), ec);
}

std::vector<std::string> Tree::entries(std::string_view dir) const {
  std::vector<std::string> names;
  std::error_code ec;
  for (std::filesystem::directory_iterator it(at(dir), ec), end; !ec && it != end; it.increment(ec)) {
    names.push_back(it->path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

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
std::optional<std::uint64_t> status_field(const std::string& status, std::string_view key, bool hex) {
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

Machine machine_of(const std::filesystem::path& root, const Layout& layout, const ProcessFacts& facts) {
  Machine m{Tree(root), layout, facts, {}, {}, {}};
  std::istringstream words(m.tree.read("/proc/cmdline").value_or(""));
  for (std::string w; words >> w && w != "--";) m.cmdline.push_back(w);
  const std::optional<std::string> online = m.tree.read("/sys/devices/system/cpu/online");
  if (online) m.online = parse_cpu_list(*online, kMaxCpus - 1).value_or(std::vector<int>{});
  m.status = m.tree.read("/proc/self/status").value_or("");
  return m;
}

}  // namespace ehlc::io::doctor::detail

namespace ehlc::io::doctor {

std::optional<std::vector<int>> parse_cpu_list(std::string_view text, int last_cpu) {
  std::vector<int> cpus;
  if (text.empty()) return cpus;
  if (text == "all") text = "0-N";
  const auto cpu = [last_cpu](std::string_view s) -> std::optional<long long> {
    return s == "N" ? std::optional<long long>(last_cpu) : detail::to_number(s);
  };
  for (std::string_view group : detail::split(text, ',')) {
    const std::size_t colon = group.find(':');
    const std::string_view range = group.substr(0, colon);
    long long used = 1;
    long long size = 1;
    if (colon != std::string_view::npos) {  // "a-b:used/size": the first `used` of every `size`
      const std::vector<std::string_view> stride = detail::split(group.substr(colon + 1), '/');
      if (stride.size() != 2) return std::nullopt;
      used = detail::to_number(stride[0]).value_or(0);
      size = detail::to_number(stride[1]).value_or(0);
      if (used < 1 || size < used) return std::nullopt;
    }
    const std::size_t dash = range.find('-');
    const std::optional<long long> first = cpu(range.substr(0, dash));
    const std::optional<long long> last = dash == std::string_view::npos ? first : cpu(range.substr(dash + 1));
    if (!first || !last || *first < 0 || *last < *first || *last >= detail::kMaxCpus) return std::nullopt;
    for (long long start = *first; start <= *last; start += size) {
      for (long long c = start; c < start + used && c <= *last; ++c) cpus.push_back(static_cast<int>(c));
    }
  }
  std::sort(cpus.begin(), cpus.end());
  cpus.erase(std::unique(cpus.begin(), cpus.end()), cpus.end());
  return cpus;
}

}  // namespace ehlc::io::doctor
