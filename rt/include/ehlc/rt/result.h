// What a run of the runtime returns and where its records go (runtime.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "ehlc/rt/loop_stats.h"
#include "ehlc/rt/realtime_setup.h"
#include "ehlc/rt/record.h"
#include "ehlc/rt/safety.h"

namespace ehlc::rt {

/// The overrun events (AxisEvent::Kind::kTicksSkipped) a result keeps: the first of a run, in
/// order; the rest are counted (RunResult::overrun_events) and in stats.overruns, and
/// every one still reaches the events observer. A slow VM overruns thousands of times an hour,
/// and a list that grows with them grew the controller's heap by 1 MiB in a soak (a vector's
/// doubling, docs/reliability.md). Every other event is kept: a run has few of them.
inline constexpr std::size_t kOverrunEventsKept = 1024;
/// The event list's capacity reserved with the result, before tick 0: the overruns kept and
/// room for the other events of a run (transitions, trips, refusals).
inline constexpr std::size_t kEventsReserved = kOverrunEventsKept + 256;

template <typename Model>
struct RunResult {
  explicit RunResult(Model model) : final_model(std::move(model)) { events.reserve(kEventsReserved); }
  std::uint64_t command_hash = 0;  ///< CommandHash of every tick's command (command_hash.h)
  LoopStats stats;
  std::uint64_t snapshots_published = 0;
  std::uint64_t snapshots_rejected = 0;  ///< batches the law refused, or with a dropped sample
  std::uint64_t publish_timeouts = 0;
  std::uint64_t learner_ring_overflows = 0;
  std::uint64_t telemetry_ring_overflows = 0;
  /// Live-statistics intervals the stats ring dropped (the telemetry thread 16 intervals late):
  /// never given to the stats observer. The counters of the next interval still cover them.
  std::uint64_t stats_dropped = 0;
  /// Real time: how often the learner and the telemetry thread woke to find their ring empty
  /// (a doorbell's ring once per batch, or its timeout); lockstep: 0, as they poll.
  std::uint64_t learner_wakeups = 0;
  std::uint64_t telemetry_wakeups = 0;
  /// The axis stopped before the run's last tick (stop.cause says why; stats.ticks when).
  bool ended_early = false;
  Model final_model;  ///< the learner's model at the end
  RealtimeReport realtime;
  StopReport stop;                   ///< how the axis ended the run (safety.h)
  std::vector<AxisEvent> events;     ///< what the fast thread reported, in order (kOverrunEventsKept)
  std::uint64_t events_dropped = 0;  ///< the event ring's overflows: never reached the slow side
  std::uint64_t overrun_events = 0;  ///< overrun events drained; those beyond kOverrunEventsKept are not in `events`
  std::string learner_error;         ///< non-empty: the learner threw; compensation froze (degraded)
  std::string telemetry_error;       ///< non-empty: an observer threw and was not called again
};

/// Called on the slow side with every tick's record (telemetry, recording); may be empty.
template <typename Sample>
using RecordSink = std::function<void(const TickRecord<Sample>&)>;

/// A model snapshot as the learner publishes it.
struct SnapshotInfo {
  std::uint64_t version = 0;          ///< 1 for the first learnt batch
  std::uint64_t activation_tick = 0;  ///< the tick from which the fast thread runs it
  bool accepted = true;               ///< false: the batch was refused, the last accepted model republished
};

/// Called on the learner thread with each snapshot before it is published; may be empty.
template <typename Model>
using SnapshotSink = std::function<void(const SnapshotInfo&, const Model&)>;

/// The fast loop's statistics over one interval (LoopConfig::stats_every_ticks), computed by
/// the fast thread at the interval's last tick and handed through a ring, so they can be read
/// while the loop runs without a lock on its side. Durations in ns; counters since tick 0.
struct IntervalStats {
  std::uint64_t ticks = 0;           ///< ticks run so far
  std::uint64_t interval_ticks = 0;  ///< ticks the quantiles cover
  std::uint64_t wake_p50_ns = 0, wake_p99_ns = 0, wake_max_ns = 0;
  std::uint64_t compute_p50_ns = 0, compute_p99_ns = 0, compute_max_ns = 0;
  std::uint64_t overruns = 0;
  std::uint64_t skipped_ticks = 0;
  std::uint64_t late_snapshots = 0;
  std::uint64_t sensor_misses = 0;
  std::uint64_t ring_overflows = 0;  ///< records the learner and telemetry rings dropped
};

/// Called on the telemetry thread with each interval's statistics; may be empty.
using StatsSink = std::function<void(const IntervalStats&)>;

/// Called on the telemetry thread (or, single-threaded, the caller's) with each of the axis's
/// events (safety.h); may be empty.
using EventSink = std::function<void(const AxisEvent&)>;

/// Called on the caller's thread (kRealtime) once every thread of the run has applied its
/// real-time settings, before tick 0: what took effect, as read back from the kernel; may be empty.
using RealtimeSink = std::function<void(const RealtimeReport&)>;

/// Everything a run hands to the slow side (each may be empty). An observer that throws is not
/// called again, and the others go on; RunResult::telemetry_error names it and says why (a
/// snapshots observer that throws is not a learner fault: compensation goes on learning).
template <typename Sample, typename Model>
struct RunObservers {
  RecordSink<Sample> records;
  SnapshotSink<Model> snapshots;
  StatsSink stats;  ///< kLockstep and kRealtime only
  EventSink events;
  RealtimeSink realtime;  ///< kRealtime only
};

}  // namespace ehlc::rt
