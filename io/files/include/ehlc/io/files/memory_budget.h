// The memory a scenario's run would hold at its peak, computed from the scenario before
// anything runs, against a budget: a run of `seconds = 1e6` at a 10 us period would keep 10^11
// ticks' records, so it is refused before its first tick rather than failing hours in.
#pragma once

#include <cstdint>
#include <string>

namespace ehlc::io {

/// The default budget: half the physical memory (sysconf), so that a run never swaps the
/// machine out; `ehlc run --memory-budget-mb` and `ehlc results --memory-budget-mb` set another.
std::uint64_t default_memory_budget_bytes();

/// "1.5 GiB", "320.0 MiB", "512 bytes".
std::string describe_bytes(double bytes);

/// Throws ConfigError "WHERE: the run would need about NEED (WHAT), more than the memory budget
/// of BUDGET (...)" when `need_bytes` exceeds `budget_bytes` (0: the default budget).
void check_memory_budget(double need_bytes, std::uint64_t budget_bytes, const std::string& where,
                         const std::string& what);

}  // namespace ehlc::io
