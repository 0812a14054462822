// Loop statistics of the fast thread: wake-up latency and compute-time histograms with fixed
// bins, and event counters. Written by the fast thread only (plain, lock-free); read by others
// once the loop has stopped.
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>

namespace ehlc::rt {

/// Histogram of durations in ns: 1 us bins up to 5 ms, then one overflow bin; exact min/max.
class LatencyHistogram {
 public:
  static constexpr std::size_t kBins = 5000;
  static constexpr std::uint64_t kBinNs = 1000;

  // [rt-begin] recorded by the fast thread every tick
  void record(std::int64_t ns) noexcept {
    const std::uint64_t v = ns < 0 ? 0 : static_cast<std::uint64_t>(ns);
    const std::size_t bin = v / kBinNs < kBins ? static_cast<std::size_t>(v / kBinNs) : kBins;
    ++bins_[bin];
    ++count_;
    if (v < min_) min_ = v;
    if (v > max_) max_ = v;
  }
  /// Empties the histogram (a bounded fill of its fixed bins).
  void clear() noexcept {
    bins_.fill(0);
    count_ = 0;
    min_ = UINT64_MAX;
    max_ = 0;
  }
  // [rt-end]
  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }
  [[nodiscard]] std::uint64_t min_ns() const noexcept { return count_ == 0 ? 0 : min_; }
  [[nodiscard]] std::uint64_t max_ns() const noexcept { return max_; }
  /// Upper edge of the bin holding the q-quantile (q in [0, 1]), capped by the maximum.
  [[nodiscard]] std::uint64_t quantile_ns(double q) const noexcept;
  /// "min/p50/p99/p99.9/max" in us.
  [[nodiscard]] std::string summary_us() const;
  /// The counts: bin b holds [b, b + 1) us, the last one (index kBins) everything from 5 ms on.
  /// For merging histograms of several runs (io/tools/latency_bench.h).
  [[nodiscard]] std::span<const std::uint64_t> bins() const noexcept { return bins_; }

 private:
  std::array<std::uint64_t, kBins + 1> bins_{};
  std::uint64_t count_ = 0;
  std::uint64_t min_ = UINT64_MAX;
  std::uint64_t max_ = 0;
};

struct LoopStats {
  /// Real-time mode: the tick's start minus the instant it was due: its deadline, or its
  /// frame's arrival when that came first (PlantIo::wait_from_rt).
  LatencyHistogram wake_latency;
  /// Real-time ticks that were due on their frame's arrival, before the deadline.
  std::uint64_t arrival_ticks = 0;
  LatencyHistogram compute;             ///< tick start to command written
  std::uint64_t ticks = 0;              ///< the run's ticks gone by: run, or skipped after an overrun
  std::uint64_t overruns = 0;           ///< ticks that ended after the next deadline
  std::uint64_t skipped_ticks = 0;      ///< ticks skipped after overruns (never run, never commanded)
  std::uint64_t sensor_misses = 0;      ///< ticks without a fresh sensor frame
  std::uint64_t invalid_frames = 0;     ///< frames the law refused (a signal missing or not finite)
  std::uint64_t snapshots_applied = 0;  ///< snapshots taken by the fast thread
  std::uint64_t late_snapshots = 0;     ///< applied after their activation tick (deadline misses)
  std::uint64_t max_snapshot_delay_ticks = 0;
  std::uint64_t lockstep_waits = 0;  ///< ticks at which lockstep waited for the learner
  std::int64_t loop_wall_ns = 0;     ///< wall time of the fast loop, first tick to last
  /// kRealtime with LoopConfig::start_ns: the periods tick 0 came after start_ns, because the
  /// run's setup (its threads, their real-time settings, the report) outlasted it; the phase
  /// is kept, and the instants that passed are neither woken for nor counted as latency.
  std::uint64_t start_shift_periods = 0;
};

}  // namespace ehlc::rt
