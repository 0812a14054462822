// The fast thread's clock: CLOCK_MONOTONIC in nanoseconds, and an absolute sleep until a
// deadline (clock_nanosleep with TIMER_ABSTIME, resumed after a signal), so periodic
// deadlines do not drift with the time a tick takes.
#pragma once

#include <cstdint>

namespace ehlc::rt {

// [rt-begin] called by the fast thread every tick
/// CLOCK_MONOTONIC, ns.
std::int64_t now_ns() noexcept;
/// Sleeps until CLOCK_MONOTONIC reaches `deadline_ns` (returns at once if it has).
void sleep_until_ns(std::int64_t deadline_ns) noexcept;
// [rt-end]

/// The calling thread's page faults and context switches so far (getrusage, RUSAGE_THREAD): a
/// system call, no allocation, no lock. False if the kernel refused.
bool thread_usage(std::int64_t& minor_faults, std::int64_t& major_faults, std::int64_t& voluntary_switches,
                  std::int64_t& involuntary_switches) noexcept;

}  // namespace ehlc::rt
