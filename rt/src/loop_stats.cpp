#include "ehlc/rt/loop_stats.h"

#include <cstdio>

namespace ehlc::rt {

// [rt-begin] the fast thread computes its live statistics once per interval
std::uint64_t LatencyHistogram::quantile_ns(double q) const noexcept {
  if (count_ == 0) return 0;
  const auto target = static_cast<std::uint64_t>(q * static_cast<double>(count_ - 1)) + 1;
  std::uint64_t seen = 0;
  for (std::size_t b = 0; b <= kBins; ++b) {
    seen += bins_[b];
    if (seen >= target) {
      const std::uint64_t edge = b == kBins ? max_ : (b + 1) * kBinNs;
      return edge < max_ ? edge : max_;
    }
  }
  return max_;
}
// [rt-end]

std::string LatencyHistogram::summary_us() const {
  char buf[160];
  std::snprintf(buf, sizeof buf, "min %.1f  p50 %.1f  p99 %.1f  p99.9 %.1f  max %.1f us",
                static_cast<double>(min_ns()) / 1e3, static_cast<double>(quantile_ns(0.5)) / 1e3,
                static_cast<double>(quantile_ns(0.99)) / 1e3, static_cast<double>(quantile_ns(0.999)) / 1e3,
                static_cast<double>(max_ns()) / 1e3);
  return buf;
}

}  // namespace ehlc::rt
