// The controller as a service (`ehlc serve`, docs/deploy.md): one run of a control scenario,
// served without a run length, as segments:
//
//   disabled --enable--> segment n (enabling -> running -> ...) --stop--> disabled
//                                                               --trip--> faulted --reset--> disabled
//
// A segment starts only on the operator's enable, from the model the last segment ended with
// (learning carried over); it runs until the operator's stop, a trip or a signal. After a
// trip the axis waits faulted for a reset, then for an enable: nothing restarts by itself. A
// signal (SIGTERM, as systemd stops a service) ends the segment through the safe stop and the
// service with it.
//
// Memory does not grow with time: the records of a segment are reduced as they come
// (SegmentTally, O(1)); live telemetry is the DDS node's; the learnt model is kept in
// checkpoints (checkpoint_dir.h) on the checkpoint thread of io/files/checkpoint.h.
//
// Where the segments run is a ServiceAxis: the DDS controller node (dds_axis.h) or the
// simulated plant in process with a scripted operator (local_axis.h).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "ehlc/control/compensation.h"
#include "ehlc/fuzzy/rule_base.h"
#include "ehlc/io/base/stop.h"
#include "ehlc/io/files/records.h"
#include "ehlc/io/service/recorder.h"
#include "ehlc/rt/config.h"
#include "ehlc/rt/result.h"
#include "ehlc/rt/safety.h"

namespace ehlc::io::service {

/// A segment's run length: no end but a stop, a trip or a signal (2^52 ticks, 142 years at 1 kHz,
/// within a double's exact integers).
inline constexpr std::uint64_t kUnboundedTicks = std::uint64_t{1} << 52;

/// A segment's records reduced as they come, on the telemetry thread: constant memory whatever
/// its length. The error y_ref - y counts while the axis runs, from `settle_ticks` after the
/// segment's first running tick.
class SegmentTally {
 public:
  explicit SegmentTally(std::uint64_t settle_ticks = 0) noexcept : settle_(settle_ticks) {}

  void add_from_telemetry(const CompensationRecord& r) noexcept;

  [[nodiscard]] std::uint64_t counted() const noexcept { return counted_; }
  /// 0 when nothing counted.
  [[nodiscard]] double rms_error_m() const noexcept;
  [[nodiscard]] double max_error_m() const noexcept { return max_abs_; }

 private:
  std::uint64_t settle_;
  std::uint64_t counted_ = 0;
  std::uint64_t first_running_ = std::numeric_limits<std::uint64_t>::max();
  double sum_sq_ = 0.0;
  double max_abs_ = 0.0;
};

/// What the service's watchdog reads (notify.h): the service loop's own beat, and the fast
/// thread's heartbeat (rt::AxisControl::heartbeat) copied by the segment's watcher. All relaxed
/// atomics: written by the service's threads, read by the notifier's.
class Liveness {
 public:
  /// The service's loop answered (waiting disabled, or watching a segment).
  void loop_beat() noexcept { loop_.fetch_add(1, std::memory_order_relaxed); }
  /// A segment runs (true) or the axis waits (false).
  void set_enabled(bool on) noexcept { enabled_.store(on, std::memory_order_relaxed); }
  void set_fast(std::uint64_t heartbeat) noexcept { fast_.store(heartbeat, std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t loop() const noexcept { return loop_.load(std::memory_order_relaxed); }
  [[nodiscard]] std::uint64_t fast() const noexcept { return fast_.load(std::memory_order_relaxed); }
  [[nodiscard]] bool enabled() const noexcept { return enabled_.load(std::memory_order_relaxed); }

 private:
  std::atomic<std::uint64_t> loop_{0};
  std::atomic<std::uint64_t> fast_{0};
  std::atomic<bool> enabled_{false};
};

/// Where the service says what it does: each event as one line on `out` (journald's), and the
/// state for systemd (notify.h); may be empty.
class ServiceStatus {
 public:
  ServiceStatus() = default;
  ServiceStatus(const ServiceStatus&) = delete;
  ServiceStatus& operator=(const ServiceStatus&) = delete;
  virtual ~ServiceStatus() = default;
  /// Once: the service is up (the real-time setup reported, the plant there).
  virtual void ready() {}
  /// The axis's state in a line: "disabled, waiting for an enable; segment 2 ...".
  virtual void status(const std::string& text) { (void)text; }
};

/// One segment's work for a ServiceAxis.
struct Segment {
  std::uint32_t index = 0;  ///< 0 for the first of the service
  const control::CompensationLaw* law = nullptr;
  const fuzzy::RuleBase* model = nullptr;
  rt::RuntimeConfig config;  ///< loop.ticks kUnboundedTicks but in tests
  rt::RunObservers<control::CompensationSample, fuzzy::RuleBase> observers;
  rt::AxisControl* axis = nullptr;  ///< the segment's: the watcher reads it, a signal stops it
};

/// Where the segments run: the plant and the operator.
class ServiceAxis {
 public:
  ServiceAxis() = default;
  ServiceAxis(const ServiceAxis&) = delete;
  ServiceAxis& operator=(const ServiceAxis&) = delete;
  virtual ~ServiceAxis() = default;
  /// Disabled or faulted: takes the operator's requests until an enable (true) or until the
  /// service is to end (false: a signal, the time limit, no operator left), calling `beat` at
  /// least every 50 ms while it waits. Says each request's answer on `out`.
  virtual bool await_enable(const std::function<void()>& beat, std::ostream& out) = 0;
  /// Before the service says it is ready: waits until its plant is there (over DDS, the plant
  /// node's state writer matched), calling `beat` as await_enable does; false if the service is
  /// to end first. In process the plant is always there.
  virtual bool await_plant(const std::function<void()>& beat, std::ostream& out) {
    (void)beat;
    (void)out;
    return true;
  }
  /// Runs one segment (rt::run against the plant) and returns how it ended.
  virtual CompensationResult run_segment(const Segment& segment, std::ostream& out) = 0;
  /// The axis between segments: "disabled", "faulted (sensor stale)".
  [[nodiscard]] virtual std::string state_text() const = 0;
  /// The axis between segments: disabled or faulted.
  [[nodiscard]] virtual rt::AxisState state() const = 0;
  /// The operator's hand on learning before the next segment (`ehlc axis freeze|learn|revert`):
  /// whether it is frozen, and the checkpoint a revert asked for (0: none; taken once).
  struct LearningHand {
    bool frozen = false;
    std::uint64_t revert = 0;
  };
  virtual LearningHand take_learning_hand() { return {}; }
};

struct SegmentReport;

/// The service's options (`ehlc serve`).
struct ServiceOptions {
  std::filesystem::path state_dir;  ///< the checkpoints' folder; empty: none kept
  std::size_t keep_checkpoints = 5;
  double checkpoint_every_s = 60.0;
  bool any_plant = false;          ///< load a checkpoint learnt under another plant's parameters
  std::uint32_t max_segments = 0;  ///< 0: no limit (tests)
  std::uint64_t segment_ticks = kUnboundedTicks;
  std::uint64_t settle_ticks = 0;  ///< each segment's error counted from this many ticks after its start
  /// Called on the service's thread with each segment's report as it ends (the week's
  /// benchmark samples its days there); may be empty.
  std::function<void(const SegmentReport&)> on_segment;
  RecordingOptions recording;  ///< the telemetry on disk (recorder.h); no folder: none
};

/// What the service needs of its run: the law, the starting model and the run's runtime
/// configuration, and the identity its checkpoints must carry ("<scenario>/<run> plant <hash>").
struct ServedRun {
  std::string name;  ///< "<scenario>/<run>"
  control::CompensationConfig law;
  fuzzy::RuleBase model;
  rt::RuntimeConfig runtime;
  std::uint64_t parameter_hash = 0;  ///< the plant's (io/dds parameter_hash)
  bool learns = true;
};

/// A segment as it ended, for the report and the tests.
struct SegmentReport {
  std::uint32_t index = 0;
  std::uint64_t ticks = 0;
  std::uint64_t counted = 0;  ///< the ticks the error is over
  rt::StopReport stop;
  double rms_error_m = 0.0;
  double max_error_m = 0.0;
  std::uint64_t versions = 0;        ///< the model's versions learnt in the segment (accepted batches)
  std::uint64_t total_versions = 0;  ///< since the model's first (checkpoints resumed included)
  std::size_t null_rules = 0;
  std::uint64_t command_hash = 0;
  std::string checkpoint;  ///< the file its model was saved to (empty: none)
};

struct ServiceReport {
  std::vector<SegmentReport> segments;
  RecorderStats recording;   ///< with a recorder: what it did
  std::string resumed_from;  ///< the checkpoint the service started from (empty: the run's model)
  std::string end;           ///< why the service ended
  int exit_code = 0;         ///< 0 on a signal or the operator's end; 4 after a trip not reset
};

/// Runs the service until the axis says it ends, or a signal. Throws std::runtime_error when a
/// segment cannot start (the plant refused it) or a checkpoint cannot be written at the start.
ServiceReport run_service(ServedRun& run, ServiceAxis& axis, const ServiceOptions& options, StopFlag& stop,
                          Liveness& live, ServiceStatus& status, std::ostream& out);

}  // namespace ehlc::io::service
