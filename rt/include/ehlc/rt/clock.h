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

}  // namespace ehlc::rt
