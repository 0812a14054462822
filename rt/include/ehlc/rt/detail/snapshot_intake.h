// Internal to the runtime: the fast thread's side of the snapshot exchange in kLockstep and
// kRealtime (fast_loop.h): which of the learner's snapshots (threaded_channels.h) is active at
// a tick. Lockstep waits for the one due; real time never waits, counts the late ones, and
// freezes compensation (degraded) on a learner that failed or stalled.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <thread>

#include "ehlc/control/law.h"
#include "ehlc/rt/activation.h"
#include "ehlc/rt/clock.h"
#include "ehlc/rt/config.h"
#include "ehlc/rt/detail/run_common.h"
#include "ehlc/rt/detail/supervisor.h"
#include "ehlc/rt/detail/threaded_channels.h"
#include "ehlc/rt/loop_stats.h"
#include "ehlc/rt/safety.h"

namespace ehlc::rt::detail {

template <control::ControlLaw Law>
class SnapshotIntake {
 public:
  using Model = typename Law::Model;

  SnapshotIntake(const RuntimeConfig& c, const ActivationSchedule& schedule, ThreadedChannels<Law>& ch) noexcept
      : c_(c), schedule_(schedule), ch_(ch) {}

  // [rt-begin] the fast loop's snapshot exchange
  /// The snapshot active now.
  [[nodiscard]] const Snapshot<Model>& active_from_rt() const noexcept { return ch_.buffer.current_from_rt(); }
  /// Compensation frozen (degraded): no snapshot is taken any more.
  [[nodiscard]] bool frozen() const noexcept { return frozen_; }

  // Lockstep: at an activation tick, wait for that snapshot (simulation, not real time). A
  // learner that failed freezes compensation; one that does not answer within the lockstep
  // timeout fails the run (StopCause::kTimeout).
  void take_in_lockstep_from_rt(std::uint64_t t, LoopStats& stats, Supervisor& sup) noexcept {
    if (!schedule_.activates_at(t)) return;
    if (ch_.buffer.peek_from_rt() == nullptr) {
      ++stats.lockstep_waits;
      const std::int64_t give_up = now_ns() + static_cast<std::int64_t>(c_.safety.lockstep_timeout_s * 1e9);
      ch_.learner_bell.ring_from_rt();  // it has the batch: learning it, or about to
      while (ch_.buffer.peek_from_rt() == nullptr) {
        // acquire: pairs with the learner's release store, after its error was kept
        if (ch_.learner_failed.load(std::memory_order_acquire)) {
          freeze_from_rt(t, sup, 1.0);
          return;
        }
        if (now_ns() > give_up) {
          sup.trip_from_rt(t, StopCause::kTimeout, c_.safety.lockstep_timeout_s);
          frozen_ = true;
          return;
        }
        (void)ch_.snapshot_bell.wait(ch_.kLockstepPollNs);
      }
    }
    // Logical time is the whole point of lockstep: a snapshot for another tick would be a
    // broken invariant, not a recoverable condition.
    if (ch_.buffer.peek_from_rt()->activation_tick != t) std::abort();
    (void)ch_.buffer.take_from_rt();
    ++stats.snapshots_applied;
  }

  // Real time: never wait; take a snapshot once its activation tick has come, late ones
  // counted. Not after the axis stopped running (compensation stays as it was for the stop),
  // nor once the learner failed or stalled beyond SafetyConfig::learner_stall_s (degraded).
  void take_in_real_time_from_rt(std::uint64_t t, LoopStats& stats, Supervisor& sup) noexcept {
    ActivationLog* log = c_.test.activation_log;
    if (log != nullptr && t < log->tick_check_ns.size()) log->tick_check_ns[t] = now_ns();
    if (frozen_ || !sup.running()) return;
    if (ch_.learner_failed.load(std::memory_order_relaxed)) {
      freeze_from_rt(t, sup, 1.0);
      return;
    }
    if (t < c_.loop.ticks) due_ = schedule_.activations_through(t);
    const Snapshot<Model>* next = ch_.buffer.peek_from_rt();
    if (next == nullptr || next->activation_tick > t) {
      // A stall: no progress for learner_stall_s, counted from the later of the last snapshot
      // applied and the tick before the oldest one due was (whether or not the ticks around it
      // ran: an overrun may have skipped them).
      const auto stall =
          static_cast<std::uint64_t>(c_.safety.learner_stall_s * 1e9 / static_cast<double>(c_.loop.period_ns));
      if (due_ > stats.snapshots_applied) {
        const std::uint64_t due_tick = schedule_.nth_activation_tick(stats.snapshots_applied);
        const std::uint64_t from = std::max(applied_tick_, due_tick > 0 ? due_tick - 1 : 0);
        if (t - from > stall) freeze_from_rt(t, sup, 2.0);
      }
      return;
    }
    // Every snapshot due by now, in order (several only after a stall: each applied, and late).
    for (std::size_t n = 0; n < kSnapshotSlots && next != nullptr && next->activation_tick <= t; ++n) {
      const std::uint64_t delay = t - next->activation_tick;
      if (log != nullptr && log->applied_count < log->applied.size()) {
        log->applied[log->applied_count++] = {next->version, next->activation_tick, t};
      }
      (void)ch_.buffer.take_from_rt();
      ++stats.snapshots_applied;
      applied_tick_ = t;
      if (delay > 0) {
        ++stats.late_snapshots;
        if (delay > stats.max_snapshot_delay_ticks) stats.max_snapshot_delay_ticks = delay;
      }
      next = ch_.buffer.peek_from_rt();
    }
  }

 private:
  void freeze_from_rt(std::uint64_t t, Supervisor& sup, double why) noexcept {
    frozen_ = true;
    sup.learner_degraded_from_rt(t, why);
  }
  // [rt-end]

  const RuntimeConfig& c_;
  const ActivationSchedule& schedule_;
  ThreadedChannels<Law>& ch_;
  bool frozen_ = false;             // compensation frozen (degraded)
  std::uint64_t due_ = 0;           // activations due so far (kRealtime)
  std::uint64_t applied_tick_ = 0;  // the tick the last snapshot was applied
};

}  // namespace ehlc::rt::detail
