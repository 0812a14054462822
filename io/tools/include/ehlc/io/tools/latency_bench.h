// The latency and jitter benchmark of the real loop (`ehlc bench latency`,
// bench/bench_latency.cpp): the fast thread with the real tick, the learner learning and a
// telemetry observer taking every record, as `ehlc control --rt` runs them, beside cyclictest
// (rt-tests) with the same period, priority and CPU. The two run in interleaved blocks of equal
// length, ours then cyclictest's, again and again, so that what the machine does meanwhile (a
// neighbour's build, the host's other guests) falls on both; at each rate, quiet and with
// stress-ng loading both CPUs at normal priority.
//
// Measured, for both: the wake-up latency (the time woken minus the deadline), in 1 us bins up
// to 5 ms (rt/loop_stats.h); for ours also the tick's compute time (its start to its command
// written). A quantile is the upper edge of the 1 us bin that holds it, for both programs alike
// (cyclictest counts whole microseconds, truncated, as the bins do); min and max are as measured.
// Deadline misses: ours, the ticks that ended after the next deadline (rt::LoopStats::overruns:
// wake-up latency plus compute beyond a period); cyclictest's, its wake-ups at least one period
// late (it computes nothing after waking).
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <vector>

#include "ehlc/io/base/config.h"
#include "ehlc/io/base/stop.h"
#include "ehlc/rt/loop_stats.h"

namespace ehlc::io {

namespace latency_bench {

/// What runs beside the benchmark: nothing, or `stress-ng --cpu 2` on CPUs 0 and 1.
enum class Load : std::uint8_t { kQuiet, kLoaded };
/// --loads.
inline constexpr Named<Load> kLoadNames[] = {{"quiet", Load::kQuiet}, {"loaded", Load::kLoaded}};

struct Options {
  std::vector<std::int64_t> rates_hz{1000, 10000};  ///< each period a whole number of us (cyclictest's -i)
  std::vector<Load> loads{Load::kQuiet, Load::kLoaded};
  /// Each block, ours or cyclictest's, this long at its rate: one length for every rate, or one
  /// per rate in the order of `rates_hz` (the CI's smoke: 2 s at 1 kHz, 10 s at 10 kHz).
  std::vector<double> block_seconds{10.0};
  double minutes = 4.0;                             ///< the whole run, split evenly into pairs over the conditions
  int pairs = 0;                                    ///< > 0: this many pairs per condition, whatever `minutes`
  std::filesystem::path out_dir = "bench-latency";  ///< latency.json and latency.png
  std::filesystem::path plot_dir;                   ///< holds latency_figure.py (cli::plot_dir())
  /// Where a stop request (SIGINT, SIGTERM) comes from; not owned; may be null.
  StopFlag* stop = nullptr;
  /// Our blocks against a plant node over DDS (`--dds`): each block a fresh `ehlc plant-node
  /// --timing realtime` (this program, `ehlc_program`) on CPU 0 at SCHED_FIFO 50, where a NIC's
  /// IRQ threads sit on PREEMPT_RT, and our controller node's side (its DDS I/O thread at FIFO 70
  /// on CPU 0, Cyclone's threads, the telemetry topics) beside the fast thread; cyclictest's
  /// blocks as without.
  bool dds = false;
  int domain = 0;                      ///< the DDS domain of the plant node and the controller
  std::filesystem::path ehlc_program;  ///< the `ehlc` executable, for `ehlc plant-node`
};

/// Throws ConfigError naming the option that is out of range: a rate whose period is not a whole
/// number of microseconds or lies outside [10 us, 1 s], a rate or load given twice, no rate or
/// load, a block shorter than 1 s, no pair, a DDS domain outside [0, 232], --dds without the
/// ehlc program.
void validate(const Options& options);

/// The block length at the rate_index-th rate (Options::block_seconds).
[[nodiscard]] double block_seconds_at(const Options& options, std::size_t rate_index);

/// The pairs each (rate, load) condition runs: `pairs`, or `minutes` split evenly (at least 1).
[[nodiscard]] int pairs_per_condition(const Options& options);

/// Durations of several blocks merged, in rt::LatencyHistogram's bins.
class Histogram {
 public:
  Histogram();
  void add(const rt::LatencyHistogram& h);
  /// `count` samples in bin `bin` (kBins: 5 ms and beyond), measured to the microsecond.
  void add_bin(std::size_t bin, std::uint64_t count);
  /// Exact extremes, when known (cyclictest's, in whole us).
  void add_extremes(std::uint64_t min_ns, std::uint64_t max_ns);
  void merge(const Histogram& other);
  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }
  [[nodiscard]] std::uint64_t min_ns() const noexcept { return count_ == 0 ? 0 : min_ns_; }
  [[nodiscard]] std::uint64_t max_ns() const noexcept { return max_ns_; }
  /// The upper edge of the bin that holds the q-quantile; in the last bin, the maximum.
  [[nodiscard]] std::uint64_t quantile_ns(double q) const noexcept;
  /// Samples at or above `ns` (a whole number of us, below 5 ms).
  [[nodiscard]] std::uint64_t at_least(std::uint64_t ns) const noexcept;
  [[nodiscard]] const std::vector<std::uint64_t>& bins() const noexcept { return bins_; }

 private:
  std::vector<std::uint64_t> bins_;
  std::uint64_t count_ = 0;
  std::uint64_t min_ns_ = UINT64_MAX;
  std::uint64_t max_ns_ = 0;
};

enum class Program : std::uint8_t { kOurs, kCyclictest };

/// One block: ours or cyclictest's, block_seconds at the condition's rate.
struct Block {
  std::size_t index = 0;  ///< its place in the whole run, from 0
  Program program = Program::kOurs;
  double started_s = 0.0;   ///< since the run began
  std::uint64_t ticks = 0;  ///< the periods it spans: block_seconds x rate
  /// Wake-up latencies recorded: cyclictest's every period; ours, the ticks run (a tick that
  /// overran skips the deadlines already past, counted in skipped_ticks, never woken for).
  std::uint64_t wakeups = 0;
  Histogram wake;
  Histogram compute;  ///< ours only
  std::uint64_t misses = 0;
  // Ours only: what else the loop did.
  std::uint64_t skipped_ticks = 0;  ///< ticks skipped after overruns (never woken for)
  std::uint64_t snapshots_applied = 0;
  std::uint64_t late_snapshots = 0;
  std::uint64_t ring_overflows = 0;  ///< records the learner and telemetry rings dropped
  std::uint64_t records = 0;         ///< records the telemetry observer took
  double tracking_rms_m = 0.0;       ///< the RMS tracking error over the block, from the records
  std::string stop;                  ///< how the axis ended ("done", or a trip)
  // Ours over DDS only (Options::dds).
  std::uint64_t sensor_misses = 0;        ///< ticks that found no fresh state and held the last one
  std::uint64_t start_shift_periods = 0;  ///< periods tick 0 came after its phased start (LoopStats)
  std::uint64_t dds_states = 0;           ///< states the I/O thread took
  std::uint64_t dds_commands = 0;         ///< commands it wrote
  Histogram dds_added;                    ///< the controller's added latency per command (state or tick to write)
};

/// One (rate, load) condition: its blocks, in run order, and their histograms merged.
struct Condition {
  std::int64_t rate_hz = 0;
  double block_seconds = 0.0;  ///< each of its blocks
  Load load = Load::kQuiet;
  std::vector<Block> blocks;
  Histogram ours_wake, ours_compute, cyclictest_wake;
  Histogram ours_dds_added;  ///< over DDS: the controller's added latency per command
  std::uint64_t ours_misses = 0, cyclictest_misses = 0;
};

/// The machine the figures were measured on.
struct Machine {
  std::string kernel_release;  ///< uname -r
  std::string kernel_version;  ///< uname -v (PREEMPT_RT on such a kernel)
  std::string realtime;        ///< /sys/kernel/realtime's content; empty: the file is absent
  long cpus = 0;               ///< online CPUs
};

struct Result {
  Machine machine;
  bool dds = false;  ///< our blocks ran against a plant node over DDS
  std::vector<Condition> conditions;
  int pairs = 0;
  bool stopped = false;  ///< a stop request ended the run before its last block
  std::string stop_reason;
  std::vector<std::string> realtime_applied;  ///< the process's and the fast thread's settings
};

/// Runs every condition's blocks (options validated), each block named on `progress` as it
/// ends. Throws rt::RealtimeRefused before the first block when the fast thread's real-time
/// settings are refused, std::runtime_error when cyclictest or stress-ng fails. The process's
/// own real-time setup is the caller's (run_command's).
[[nodiscard]] Result run(const Options& options, std::ostream& progress);

/// latency.json: the machine, the settings, and per condition both programs' summaries, the
/// ratios, the misses, every block and the merged wake-up histograms (for latency_figure.py).
[[nodiscard]] nlohmann::ordered_json to_json(const Result& result);

/// A table per condition, ours beside cyclictest's, then how to read them.
void print_report(const Result& result, std::ostream& out);

/// `figure loop_p99_over_cyclictest_1khz_quiet 1.07 x`, `loop_p999_over_cyclictest_...` and
/// `loop_misses_per_million_...`: three per condition, in run order; over DDS each name ends in
/// `_dds` (`loop_p99_over_cyclictest_1khz_quiet_dds`).
[[nodiscard]] std::vector<std::string> figure_lines(const Result& result);

/// The whole command, for `ehlc bench latency` and ehlc_bench_latency alike: checks the options
/// and the tools (cyclictest, stress-ng: std::runtime_error), applies the process's real-time
/// setup (a refused setting: rt::RealtimeRefused, nothing measured), runs, writes
/// out_dir/latency.json and out_dir/latency.png, prints the tables, how to read them and the
/// figure lines last. Returns 0, 1 when the figure could not be drawn (the JSON is written), or
/// kExitStopped (axis_safety.h) when a stop request ended it (nothing written).
int run_command(Options options, std::ostream& out);

}  // namespace latency_bench
}  // namespace ehlc::io
