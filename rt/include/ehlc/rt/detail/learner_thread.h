// Internal to the runtime: the slow (learner) thread of kLockstep and kRealtime (threaded_run.h):
// batches of the fast thread's records -> the law's learning -> snapshots published to the fast
// thread through the snapshot buffer (threaded_channels.h).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <optional>
#include <thread>
#include <vector>

#include "ehlc/control/law.h"
#include "ehlc/rt/activation.h"
#include "ehlc/rt/clock.h"
#include "ehlc/rt/config.h"
#include "ehlc/rt/detail/fast_tick.h"
#include "ehlc/rt/detail/run_common.h"
#include "ehlc/rt/detail/threaded_channels.h"
#include "ehlc/rt/realtime_setup.h"
#include "ehlc/rt/safety.h"

namespace ehlc::rt::detail {

template <control::ControlLaw Law>
class LearnerThread {
 public:
  using Model = typename Law::Model;
  using Record = TickRecord<typename Law::Sample>;

  LearnerThread(const Law& law, const Model& initial, const RuntimeConfig& c, const ObserversOf<Law>& observers,
                const ActivationSchedule& schedule, ThreadedChannels<Law>& ch, ResultOf<Law>& result)
      : law_(law),
        initial_(initial),
        c_(c),
        observers_(observers),
        schedule_(schedule),
        ch_(ch),
        result_(result),
        lockstep_(c.loop.mode == Mode::kLockstep),
        batch_end_(c.schedule.batch_ticks - 1) {}

  // The slow thread: batches of records -> the law's learning -> publish. A learner that
  // throws (bad_alloc included) stops learning and keeps draining the ring; the fast thread
  // sees learner_failed and freezes compensation on the last snapshot (degraded).
  void loop() {
    if (!lockstep_) report_ = apply_realtime_to_this_thread(c_.threads.slow, "learner thread");
    ch_.startup.ready.fetch_add(1, std::memory_order_release);  // release: the report before it
    std::optional<BatchLearner<Law>> learner;
    (void)learning_.call([&] { learner.emplace(law_, initial_); });
    std::vector<typename Law::Sample> batch;
    (void)learning_.call([&] { batch.reserve(c_.schedule.batch_ticks); });
    if (learning_.failed) failed();
    std::uint64_t expected = 0;
    bool broken = false;
    for (;;) {
      // Real time: once the fast loop has ended, what is left would only activate after the
      // end. Lockstep learns every batch, to end with the reference's model.
      // acquire: pairs with the fast thread's release store; read before the pop, so an empty
      // ring after a done flag really is the end.
      const bool done = ch_.fast_done.load(std::memory_order_acquire);
      if (!lockstep_ && done) break;
      const std::optional<Record> r = ch_.learner_ring->try_pop();
      if (!r) {
        if (done) break;
        // The learner sleeps until the fast thread rings at the end of a batch (the timeout
        // only a safety net), leaving its core (and, on a VM, the host) quiet for the fast
        // thread and the DDS I/O thread, or, in lockstep, for another run beside it.
        (void)ch_.learner_bell.wait(lockstep_ ? ch_.kLockstepPollNs : ch_.bell_timeout_ns);
        continue;
      }
      if (learning_.failed || r->tick >= c_.loop.ticks) continue;  // drained, not learnt
      // Batches whose last tick never came (skipped after an overrun, or dropped) are published
      // with what they have, so that the publishes stay the schedule's, one per batch in order.
      while (batch_end_ < r->tick) {
        if (schedule_.publishes(batch_end_)) {
          const bool ok = learning_.call([&] { learn_and_publish(*learner, batch, broken, batch_end_); });
          if (!ok) failed();
        }
        batch.clear();
        broken = false;
        batch_end_ += schedule_.batch_ticks();
      }
      // A tick the axis did not run: its batch is not learnt. After a gap (ticks skipped after
      // an overrun, a record dropped) the first sample is not learnt: it was measured across the
      // gap, under a command held for longer than a period.
      broken = broken || r->state != AxisState::kRunning;
      const bool after_gap = r->tick != expected;
      expected = r->tick + 1;
      if (schedule_.samples(r->tick) && !after_gap) batch.push_back(r->sample);
      if (!schedule_.ends_batch(r->tick)) continue;
      if (schedule_.publishes(r->tick)) {
        const bool ok = learning_.call([&] { learn_and_publish(*learner, batch, broken, r->tick); });
        if (!ok) failed();
      }
      batch.clear();
      broken = false;
      batch_end_ += schedule_.batch_ticks();
    }
    if (learner) result_.final_model = learner->model();
  }

  /// This thread's real-time setup (read once it said it is ready, or after the join).
  [[nodiscard]] const RealtimeReport& report() const noexcept { return report_; }
  /// The learner's error, if it threw (read after the join).
  [[nodiscard]] const ObserverFault& learning() const noexcept { return learning_; }
  /// The snapshots observer's fault, if it threw (read after the join).
  [[nodiscard]] const ObserverFault& snapshot_fault() const noexcept { return snapshot_fault_; }

 private:
  // The learner's error is kept (learning_): the fast thread freezes compensation.
  void failed() noexcept {
    ch_.learner_failed.store(true, std::memory_order_release);  // release: the error before the flag
    if (lockstep_) ch_.snapshot_bell.ring_from_rt();
  }

  void learn_and_publish(BatchLearner<Law>& learner, const std::vector<typename Law::Sample>& batch, bool broken,
                         std::uint64_t tick) {
    if (c_.test.learner_delay.count() > 0) std::this_thread::sleep_for(c_.test.learner_delay);
    const bool accepted = !broken && learner.learn(batch);
    if (!accepted) ++result_.snapshots_rejected;
    if (observers_.snapshots) {  // an observer that throws is not the learner's fault
      (void)snapshot_fault_.call([&] {
        observers_.snapshots({learner.version(), schedule_.activation_tick(tick), accepted}, learner.model());
      });
    }
    publish(learner, schedule_.activation_tick(tick));
  }

  void publish(const BatchLearner<Law>& learner, std::uint64_t activation_tick) {
    Snapshot<Model>* slot = nullptr;
    while ((slot = ch_.buffer.write_slot(std::chrono::milliseconds(100))) == nullptr) {
      ++result_.publish_timeouts;
      if (ch_.fast_done.load(std::memory_order_acquire)) return;  // acquire: as above; the reader is gone
    }
    slot->model = learner.model();
    slot->version = learner.version();
    slot->activation_tick = activation_tick;
    ch_.buffer.publish();
    if (lockstep_) ch_.snapshot_bell.ring_from_rt();
    ActivationLog* log = c_.test.activation_log;
    if (log != nullptr && result_.snapshots_published < log->published_ns.size()) {
      log->published_ns[result_.snapshots_published] = now_ns();
    }
    ++result_.snapshots_published;
  }

  const Law& law_;
  const Model& initial_;
  const RuntimeConfig& c_;
  const ObserversOf<Law>& observers_;
  const ActivationSchedule& schedule_;
  ThreadedChannels<Law>& ch_;
  ResultOf<Law>& result_;  // the learner's fields: snapshots, publish timeouts, final model
  const bool lockstep_;
  std::uint64_t batch_end_;       // the last tick of the batch it is filling
  ObserverFault learning_;        // the learner threw: it learns no more
  ObserverFault snapshot_fault_;  // the snapshots observer
  RealtimeReport report_;
};

}  // namespace ehlc::rt::detail
