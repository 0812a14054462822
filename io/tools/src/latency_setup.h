// Private to io/tools/src (the latency benchmark's pieces): the layout both programs run in, and
// the units and names every piece writes.
#pragma once

#include <chrono>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>

#include "ehlc/io/tools/latency_bench.h"
#include "ehlc/rt/config.h"
#include "ehlc/rt/loop_stats.h"

namespace ehlc::io::latency_bench {

using Clock = std::chrono::steady_clock;
using Hist = rt::LatencyHistogram;

// The layout both programs run in: ThreadPlacement::two_core()'s fast thread (SCHED_FIFO 80 on
// CPU 1), the rest of ours on CPU 0; cyclictest's measuring thread gets the same.
inline const rt::ThreadRealtimeConfig kFast = rt::ThreadPlacement::two_core().fast;
inline constexpr int kSlowCpu = 0;

inline std::int64_t period_ns_of(std::int64_t rate_hz) { return 1'000'000'000 / rate_hz; }
inline std::uint64_t ticks_of(std::int64_t rate_hz, double seconds) {
  return static_cast<std::uint64_t>(std::llround(seconds * static_cast<double>(rate_hz)));
}
inline double us(std::uint64_t ns) { return static_cast<double>(ns) / 1e3; }

// "1khz", "10khz", "500hz": the rate in a figure's name.
inline std::string rate_tag(std::int64_t rate_hz) {
  return rate_hz % 1000 == 0 ? std::to_string(rate_hz / 1000) + "khz" : std::to_string(rate_hz) + "hz";
}
// "1 kHz", "10 kHz", "500 Hz".
inline std::string rate_text(std::int64_t rate_hz) {
  return rate_hz % 1000 == 0 ? std::to_string(rate_hz / 1000) + " kHz" : std::to_string(rate_hz) + " Hz";
}
// "10", "2.5": seconds or minutes as given.
inline std::string seconds_text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

inline const char* program_name(Program p) { return p == Program::kOurs ? "ours" : "cyclictest"; }

inline double per_million(std::uint64_t n, std::uint64_t of) {
  return of == 0 ? 0.0 : static_cast<double>(n) * 1e6 / static_cast<double>(of);
}
// Ours over cyclictest's; both quantiles are bin edges, 1 us or more.
inline double ratio(std::uint64_t ours_ns, std::uint64_t peer_ns) {
  return peer_ns == 0 ? 0.0 : static_cast<double>(ours_ns) / static_cast<double>(peer_ns);
}

}  // namespace ehlc::io::latency_bench
