// `ehlc record`: a third participant beside the controller and the plant. It subscribes to the
// controller's reports of one axis (run descriptions, telemetry, rule-base versions, loop
// statistics, events; the table's QoS, so the transient-local descriptions and events replay)
// and, for each run it sees, writes what the offline run writes: DIR/<run>/telemetry.csv,
// metrics.json, figure.json and figure.png, and the scenario's DIR/metrics.json. The scenario
// is the description's own text, and the files are made by the offline run's functions
// (io/experiments/include/ehlc/io/experiments/run_outputs.h), so the same records give the same bytes (docs/dds.md).
//
// Telemetry, rule-base versions and loop statistics carry no run index. A run takes the
// samples that arrive from its start event on, until its stop event and a drain after it; a
// stream whose tick goes back has passed on to the next run (ticks rise within a run, and each
// stream arrives in order).
#pragma once

#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <iosfwd>
#include <map>
#include <optional>
#include <vector>

#include "ehlc.h"
#include "ehlc/io/base/stop.h"
#include "ehlc/io/dds/transport.h"
#include "ehlc/io/nodes/controller_node.h"
#include "ehlc/io/rig/compensation_runtime.h"

namespace ehlc::io::dds {

struct RecordOptions {
  dds_domainid_t domain = 0;
  std::uint16_t axis = 1;
  std::filesystem::path out_dir;
  double max_seconds = 0.0;  ///< wall-clock limit; 0: none
  /// Stop after this many runs; 0: after the run whose run_index + 1 == run_count.
  std::uint32_t runs = 0;
  bool plots = true;
  std::filesystem::path plot_dir;  ///< io/plots
  /// After a run's stop event, how long its telemetry still in flight is waited for.
  std::chrono::milliseconds drain{200};
};

/// Records runs until the options or `stop` (a signal) end it; reports on `out`. Returns 0 when
/// the runs asked for were recorded or a signal ended it, 1 when --max-seconds came first or a
/// run could not be written.
int record(const RecordOptions& o, StopFlag& stop, std::ostream& out);

// ---- the parts of a recording (tests/io/nodes/recorder_test.cpp)

/// A telemetry sample as the tick record it was made from.
CompensationRecord to_record(const ehlc_ControllerTelemetry& t) noexcept;

/// One run as the recorder saw it.
struct RecordedRun {
  std::uint32_t run_index = 0;
  std::optional<RunInfo> info;              ///< the controller's description, if it arrived
  std::vector<CompensationRecord> samples;  ///< the telemetry, in arrival order
  std::vector<ehlc_RuleBaseInfo> rule_bases;
  std::optional<ehlc_LoopStatistics> statistics;  ///< the last sample
  bool stopped = false;  ///< its stop event came (else the next run's start, or the end, cut it short)
};

/// The telemetry of a run against its ticks: the samples of distinct ticks within the run, the
/// stride (the smallest tick difference seen; 1 below two samples), the samples expected at that
/// stride (ceil(ticks / stride)), the gaps (expected - samples), and of those the ones the
/// controller skipped after an overrun (each sample says how many ticks were skipped since the
/// one before it: ControllerTelemetry.skipped_before), the rest lost on the way.
struct SampleCounts {
  std::uint64_t samples = 0;
  std::uint64_t expected = 0;
  std::uint64_t gaps = 0;
  std::uint64_t stride = 1;
  std::uint64_t skipped = 0;  ///< gaps the controller skipped (never ticked)
  std::uint64_t lost = 0;     ///< gaps - skipped
  [[nodiscard]] bool every_tick() const noexcept { return stride == 1 && gaps == 0; }
};
SampleCounts count_samples(const std::vector<CompensationRecord>& samples, std::uint64_t ticks);

/// What the runtime's result says of a run, as far as the recording tells it: the command hash
/// (when every tick came), the snapshots (published: the rule-base samples; applied: those
/// activating within the run; rejected: those that repeat the version before them), late
/// snapshots, overruns and sensor misses (the last loop statistics). Not on the wire, left 0:
/// publish timeouts and the ring overflows.
CompensationResult result_of(const RecordedRun& r, const fuzzy::RuleBase& initial, std::uint64_t ticks);

/// Sorts the samples of the controller's topics into runs (the rule at the top of this file).
class RunRouter {
 public:
  using Clock = std::chrono::steady_clock;
  explicit RunRouter(std::chrono::milliseconds drain) : drain_(drain) {}

  void on_description(const RunInfo& d);
  /// An event of the axis' controller: EVENT_START opens run `run_index` (cutting short one
  /// still open), EVENT_STOP starts its drain; other kinds are ignored.
  void on_event(ehlc_EventKind kind, std::uint32_t run_index, Clock::time_point now);
  void on_telemetry(const ehlc_ControllerTelemetry& t);
  void on_rule_base(const ehlc_RuleBaseInfo& r);
  void on_statistics(const ehlc_LoopStatistics& s);

  /// The runs that have ended: stopped and drained by `now`, in their order.
  std::vector<RecordedRun> take_ended(Clock::time_point now);
  /// Every run held, ended or not (at the end of the recording), in their order.
  std::vector<RecordedRun> take_all();
  /// The description of run `run_index`, if one arrived.
  [[nodiscard]] const RunInfo* description(std::uint32_t run_index) const;

 private:
  struct Held {
    RecordedRun run;
    std::uint64_t serial = 0;
    std::optional<Clock::time_point> stop_at;
  };
  /// Where one topic's samples go: the run taking them (by serial), and those that came before
  /// any run took them.
  template <typename T>
  struct Stream {
    std::optional<std::uint64_t> target;
    std::optional<std::uint64_t> last_tick;
    std::vector<T> early;
  };
  Held* find(std::uint64_t serial);
  Held* after(std::uint64_t serial);
  template <typename T, typename Add>
  void route(Stream<T>& s, std::uint64_t tick, const T& sample, Add add);
  template <typename T, typename Add, typename Count>
  void on_start(Stream<T>& s, Held& started, Add add, Count count);
  template <typename T>
  void on_taken(Stream<T>& s, std::uint64_t serial);
  std::vector<RecordedRun> take_if(bool all, Clock::time_point now);

  std::chrono::milliseconds drain_;
  std::map<std::uint32_t, RunInfo> descriptions_;
  std::deque<Held> runs_;  ///< in the order of their start events
  std::uint64_t next_serial_ = 0;
  Stream<CompensationRecord> telemetry_;
  Stream<ehlc_RuleBaseInfo> rule_bases_;
  Stream<ehlc_LoopStatistics> statistics_;
};

}  // namespace ehlc::io::dds
