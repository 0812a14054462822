// How the runtime runs: the loop (mode, length, period), the learning schedule (which batches
// are learnt and when their snapshots become active), where the threads go, and test hooks.
// What a tick computes is the control law's (control/law.h), not configured here.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "ehlc/rt/realtime_setup.h"
#include "ehlc/rt/safety.h"

namespace ehlc::rt {

/// How the ticks are run (runtime.h describes each).
enum class Mode : std::uint8_t { kSingleThread, kLockstep, kRealtime, kSerialCycle };
/// "single-thread", "lockstep", "realtime", "serial-cycle".
const char* mode_name(Mode m) noexcept;

struct LoopConfig {
  Mode mode = Mode::kLockstep;
  std::uint64_t ticks = 10000;
  std::int64_t period_ns = 1'000'000;  ///< 1 ms; 100 us (10 kHz) works too
  /// kRealtime: the CLOCK_MONOTONIC time of tick 0, to phase the ticks against a plant's
  /// samples; 0: one period after the fast thread starts.
  std::int64_t start_ns = 0;
  /// kRealtime with a plant that starts ticks on their frames' arrival (PlantIo::wait_from_rt):
  /// > 0, after a tick due on its frame's arrival the next deadline is that arrival, plus this,
  /// plus a period, so that the schedule follows the plant's clock (its rate and its phase)
  /// rather than ours; a tick without its frame falls back a period on. 0: the fixed schedule
  /// from start_ns, which a plant clock off by 100 ppm slides through a 1 ms period in 10 s.
  std::int64_t follow_arrivals_ns = 0;
  /// Live statistics (RunObservers::stats) every this many ticks; 0: one second's worth.
  std::uint64_t stats_every_ticks = 0;
};

/// Learning in batches of B ticks; batch j's snapshot becomes active L ticks after its last
/// tick (activation.h).
struct LearningSchedule {
  bool learn = true;
  std::uint64_t learn_from_tick = 0;         ///< batches that end before this are not learnt
  std::uint32_t batch_ticks = 200;           ///< B
  std::uint32_t activation_lag_ticks = 200;  ///< L >= 1
  /// Which ticks' samples a batch learns from: the batch's first tick and every S-th after it,
  /// S in [1, B]. 1: every tick; B: one sample per batch, the first tick's (the paper's one
  /// acquisition per control cycle).
  std::uint32_t sample_every_ticks = 1;
};

/// The serial cycle (Mode::kSerialCycle): a cycle of B ticks (LearningSchedule::batch_ticks) whose
/// computation, started on the cycle's first tick with that tick's acquisition, finishes one
/// cycle later: learning, inference and, unless the regulator runs every tick, the feedback.
/// The compensation is extrapolated over that delay, c_k + gain (c_k - c_{k-1}).
struct SerialCycle {
  /// true: the feedback (P regulator) every tick from that tick's frame, only the feedforward
  /// delayed; false: the whole command computed once per cycle and held (the paper's loop).
  bool regulator_every_tick = true;
  double extrapolation_gain = 1.0;  ///< 0: no extrapolation; 1: linear, one cycle ahead
};

/// Real-time settings of the two threads (kRealtime only).
struct ThreadPlacement {
  ThreadRealtimeConfig fast;  ///< the control thread
  ThreadRealtimeConfig slow;  ///< the learner and telemetry
  /// true: a setting of the fast thread the kernel refused (a NOT applied line) is an error:
  /// the run throws before tick 0, nothing commanded (`--require-rt`).
  bool require = false;

  /// The 2-core layout: the fast thread alone on CPU 1 at SCHED_FIFO 80 with locked memory,
  /// the learner and I/O on CPU 0 with normal scheduling.
  static ThreadPlacement two_core() noexcept;
};

/// For tests: what a real-time run did with each snapshot, in storage the test sizes before the
/// run (the threads write into it and never allocate; what does not fit is not written).
struct ActivationLog {
  struct Applied {
    std::uint64_t version = 0;
    std::uint64_t activation_tick = 0;  ///< the tick it was due at
    std::uint64_t applied_tick = 0;     ///< the tick the fast thread took it at
  };
  /// Per tick: CLOCK_MONOTONIC just before the fast thread looked for a snapshot (kRealtime).
  std::vector<std::int64_t> tick_check_ns;
  std::vector<Applied> applied;  ///< the first applied_count entries are written
  std::size_t applied_count = 0;
  /// Per publish, in order (the n-th entry of `applied` is the n-th publish: none is skipped):
  /// CLOCK_MONOTONIC just after the learner published it.
  std::vector<std::int64_t> published_ns;
};

/// For tests: the fast thread's own resource usage as the kernel counts it (getrusage with
/// RUSAGE_THREAD), read when tick `warmup_ticks` begins and after the run's last tick (before
/// the stop after it), with the sleeps in between (kRealtime).
struct ThreadUsage {
  struct Counts {
    std::int64_t minor_faults = 0;
    std::int64_t major_faults = 0;
    std::int64_t voluntary_switches = 0;
    std::int64_t involuntary_switches = 0;
  };
  std::uint64_t warmup_ticks = 1000;
  Counts at_warmup;
  Counts at_end;
  std::uint64_t ticks = 0;   ///< ticks run between the two readings (skipped ones not counted)
  std::uint64_t sleeps = 0;  ///< of those, the ticks whose deadline was still ahead when they slept
  bool measured = false;     ///< both readings taken
};

/// The run's threads, for TestHooks::fail_thread.
enum class ThreadRole : std::uint8_t { kNone, kLearner, kTelemetry, kFast };

/// For tests only.
struct TestHooks {
  ThreadRole fail_thread = ThreadRole::kNone;  ///< kLockstep and kRealtime: this thread fails to start
  std::chrono::nanoseconds learner_delay{0};   ///< a slow learner: sleep before each publish
  ActivationLog* activation_log = nullptr;     ///< kRealtime: filled by the run when set
  ThreadUsage* fast_usage = nullptr;           ///< kRealtime: filled by the fast thread when set
  /// kRealtime: after an overrun, run the missed ticks back to back rather than skip them (the
  /// policy before the skip-ahead; a real plant would get a burst of commands). For tests of
  /// logical time, whose command streams must not depend on the machine's stalls.
  bool catch_up_after_overruns = false;
};

struct RuntimeConfig {
  LoopConfig loop;
  LearningSchedule schedule;
  SerialCycle serial;   ///< kSerialCycle only
  SafetyConfig safety;  ///< the axis's state machine, safe stop and watchdogs (safety.h)
  ThreadPlacement threads;
  TestHooks test;
};

/// Samples each ring between the threads holds (1.6 s at 10 kHz).
inline constexpr std::size_t kRingCapacity = 16384;
/// Snapshots the exchange between the learner and the fast thread holds (snapshot_buffer.h):
/// the one in use and up to 7 the learner has published ahead of their activation, so an
/// activation lag of up to 7 batches never makes the learner wait (a longer one makes it wait
/// for a slot, counted as publish timeouts when it waits 100 ms).
inline constexpr std::size_t kSnapshotSlots = 8;

/// Throws std::invalid_argument for a configuration the runtime cannot run (a period outside
/// [10 us, 1 s], a zero batch or lag, a batch plus lag beyond half the ring, a sample stride
/// outside [1, batch], an extrapolation gain that is not finite, a safety setting out of range).
void validate(const RuntimeConfig& config);

}  // namespace ehlc::rt
