// Internal to the runtime: what the threads of kLockstep and kRealtime (threaded_run.h) share:
// the snapshot buffer from the learner to the fast thread, the rings from the fast thread to the
// learner and to telemetry, the doorbells the slow threads sleep on, the fast loop's end and the
// learner's failure, and the threads' start (their real-time setup, then the go for tick 0).
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "ehlc/control/law.h"
#include "ehlc/rt/cache_line.h"
#include "ehlc/rt/config.h"
#include "ehlc/rt/detail/run_common.h"
#include "ehlc/rt/detail/supervisor.h"
#include "ehlc/rt/doorbell.h"
#include "ehlc/rt/record.h"
#include "ehlc/rt/result.h"
#include "ehlc/rt/snapshot_buffer.h"
#include "ehlc/rt/spsc_ring.h"

namespace ehlc::rt::detail {

/// The threads' start: each thread applies its own real-time settings as it starts and says so
/// (ready); the fast thread then waits for the go before tick 0 (threaded_run.h).
struct ThreadStart {
  std::string error;     // a thread that could not start (set before the others run)
  bool refused = false;  // a required real-time setting was refused (written before go)
  bool abort = false;    // the fast thread ends before tick 0 (written before go)
  // Each thread's release increment once its real-time report is written; the caller's release
  // store once it has the reports, before which the fast thread runs no tick.
  alignas(kFalseSharingRange) std::atomic<int> ready{0};
  alignas(kFalseSharingRange) std::atomic<bool> go{false};
};

template <control::ControlLaw Law>
struct ThreadedChannels {
  using Model = typename Law::Model;
  using Record = TickRecord<typename Law::Sample>;
  using Ring = SpscRing<Record, kRingCapacity>;
  using StatsRing = SpscRing<IntervalStats, 16>;

  ThreadedChannels(const Model& initial, const RuntimeConfig& c)
      : buffer(Snapshot<Model>{initial, 0, 0}),
        learner_ring(std::make_unique<Ring>()),
        telemetry_ring(std::make_unique<Ring>()),
        stats_ring(std::make_unique<StatsRing>()),
        events(std::make_unique<EventRing>()),
        bell_timeout_ns(2 * static_cast<std::int64_t>(c.schedule.batch_ticks) * c.loop.period_ns) {}

  // [rt-begin] the fast thread's end
  /// The fast loop has ended (or never began): the slow threads end once they have drained.
  void end_fast_from_rt() noexcept {
    // release: pairs with the acquire loads in the learner and telemetry threads, so they see
    // every record pushed before it.
    fast_done.store(true, std::memory_order_release);
    learner_bell.ring_from_rt();
    telemetry_bell.ring_from_rt();
  }
  // [rt-end]

  SnapshotBuffer<Snapshot<Model>, kSnapshotSlots> buffer;
  std::unique_ptr<Ring> learner_ring;
  std::unique_ptr<Ring> telemetry_ring;
  std::unique_ptr<StatsRing> stats_ring;
  std::unique_ptr<EventRing> events;
  // The slow threads sleep on these; the fast thread rings both once per batch (lockstep: the
  // learner's also when it waits for a snapshot or for room in the ring).
  Doorbell learner_bell;
  Doorbell telemetry_bell;
  // Lockstep: the fast thread sleeps on this for the snapshot due; the learner rings it at each
  // publish and when it fails. (Both waits in lockstep once yielded in a loop: a core each, and
  // two runs side by side on 2 cores, as `ehlc results`, the sweep and ctest -j2 run them, took
  // each other's.)
  Doorbell snapshot_bell;
  // A safety net only: two batches' time (a skipped tick rings at the next one run).
  const std::int64_t bell_timeout_ns;
  // Lockstep's safety net on its bells: a ring missed costs a run at most this much.
  static constexpr std::int64_t kLockstepPollNs = 1'000'000;
  // release by the fast thread at its end, acquire by the others
  alignas(kFalseSharingRange) std::atomic<bool> fast_done{false};
  // release by the learner once its error is kept
  alignas(kFalseSharingRange) std::atomic<bool> learner_failed{false};
  ThreadStart startup;
};

}  // namespace ehlc::rt::detail
