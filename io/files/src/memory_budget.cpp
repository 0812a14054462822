// The memory budget: the default from the physical memory, and the refusal with the figure.
#include "ehlc/io/files/memory_budget.h"

#include <unistd.h>

#include <array>
#include <cstdio>

#include "ehlc/io/base/config.h"

namespace ehlc::io {

std::uint64_t default_memory_budget_bytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES);
  const long page = ::sysconf(_SC_PAGESIZE);
  if (pages <= 0 || page <= 0) return std::uint64_t{1} << 30;  // unknown: 1 GiB
  return static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page) / 2;
}

std::string describe_bytes(double bytes) {
  std::array<char, 64> s{};
  if (bytes >= 1024.0 * 1024.0 * 1024.0) {
    (void)std::snprintf(s.data(), s.size(), "%.1f GiB", bytes / (1024.0 * 1024.0 * 1024.0));
  } else if (bytes >= 1024.0 * 1024.0) {
    (void)std::snprintf(s.data(), s.size(), "%.1f MiB", bytes / (1024.0 * 1024.0));
  } else {
    (void)std::snprintf(s.data(), s.size(), "%.0f bytes", bytes);
  }
  return s.data();
}

void check_memory_budget(double need_bytes, std::uint64_t budget_bytes, const std::string& where,
                         const std::string& what) {
  const bool by_default = budget_bytes == 0;
  const std::uint64_t budget = by_default ? default_memory_budget_bytes() : budget_bytes;
  if (!(need_bytes <= static_cast<double>(budget))) {
    throw ConfigError(
        where + "the run would need about " + describe_bytes(need_bytes) + " of memory (" + what +
        "), more than the memory budget of " + describe_bytes(static_cast<double>(budget)) +
        (by_default ? " (half the physical memory; --memory-budget-mb sets another)" : " (--memory-budget-mb)"));
  }
}

}  // namespace ehlc::io
