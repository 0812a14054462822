// Internal to the runtime: kLockstep and kRealtime (runtime.h): two threads, three with a sink.
#pragma once

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

#include "ehlc/control/law.h"
#include "ehlc/rt/activation.h"
#include "ehlc/rt/boundary.h"
#include "ehlc/rt/cache_line.h"
#include "ehlc/rt/clock.h"
#include "ehlc/rt/command_hash.h"
#include "ehlc/rt/config.h"
#include "ehlc/rt/detail/fast_tick.h"
#include "ehlc/rt/detail/run_common.h"
#include "ehlc/rt/detail/supervisor.h"
#include "ehlc/rt/doorbell.h"
#include "ehlc/rt/loop_stats.h"
#include "ehlc/rt/realtime_setup.h"
#include "ehlc/rt/record.h"
#include "ehlc/rt/result.h"
#include "ehlc/rt/safety.h"
#include "ehlc/rt/snapshot_buffer.h"
#include "ehlc/rt/spsc_ring.h"

namespace ehlc::rt::detail {

// ---- kLockstep and kRealtime: two threads (three with a sink) ----
template <control::ControlLaw Law>
class ThreadedRun {
 public:
  using Model = typename Law::Model;
  using Record = TickRecord<typename Law::Sample>;
  using Ring = SpscRing<Record, kRingCapacity>;
  using StatsRing = SpscRing<IntervalStats, 16>;

  ThreadedRun(PlantIo& plant, SetpointSource& setpoints, const Law& law, const Model& initial, const RuntimeConfig& c,
              const ObserversOf<Law>& observers, AxisControl* control)
      : plant_(plant),
        setpoints_(setpoints),
        law_(law),
        initial_(initial),
        c_(c),
        sink_(observers.records),
        observers_(observers),
        control_(control),
        stats_every_(stats_interval(c.loop)),
        lockstep_(c.loop.mode == Mode::kLockstep),
        schedule_(c.schedule, c.loop.ticks),
        result_(initial),
        buffer_(Snapshot<Model>{initial, 0, 0}),
        learner_ring_(std::make_unique<Ring>()),
        telemetry_ring_(std::make_unique<Ring>()),
        stats_ring_(std::make_unique<StatsRing>()),
        events_(std::make_unique<EventRing>()),
        interval_(std::make_unique<Interval>()),
        batch_end_(c.schedule.batch_ticks - 1) {}

  /// Throws std::runtime_error, before the first tick, when a thread cannot be started (the
  /// threads already started are stopped and joined first), or when ThreadPlacement::require
  /// is set and the fast thread's real-time setup was refused.
  ResultOf<Law> run() && {
    std::thread slow = start("learner", ThreadRole::kLearner, [this] { learner_loop(); });
    std::thread telemetry = start("telemetry", ThreadRole::kTelemetry, [this] { telemetry_loop(); });
    std::thread fast = start("fast", ThreadRole::kFast, [this] { fast_loop(); });
    const int started =
        static_cast<int>(slow.joinable()) + static_cast<int>(telemetry.joinable()) + static_cast<int>(fast.joinable());
    release_after_setup(started);
    // Only the threads that started: join() on one that did not would throw past the others.
    for (std::thread* t : {&fast, &slow, &telemetry}) {
      if (t->joinable()) t->join();
    }
    if (refused_) throw RealtimeRefused(start_error_);
    if (!start_error_.empty()) throw std::runtime_error(start_error_);
    append(result_.realtime, slow_report_);
    append(result_.realtime, telemetry_report_);
    append(result_.realtime, fast_report_);
    result_.command_hash = hash_.value();
    result_.learner_ring_overflows = learner_ring_->overflows();
    result_.telemetry_ring_overflows = telemetry_ring_->overflows();
    result_.learner_wakeups = learner_bell_.wakeups();
    result_.telemetry_wakeups = telemetry_bell_.wakeups();
    result_.learner_error = learning_.error;
    observed_.snapshots = snapshot_fault_;  // the learner's, joined
    result_.telemetry_error = observed_.error();
    return std::move(result_);
  }

 private:
  static void append(RealtimeReport& to, const RealtimeReport& from) {
    to.applied.insert(to.applied.end(), from.applied.begin(), from.applied.end());
    to.not_applied.insert(to.not_applied.end(), from.not_applied.begin(), from.not_applied.end());
  }

  // Real time: each thread applies its own settings as it starts and says so (ready_); the fast
  // thread then waits for the go before tick 0. Meanwhile, on this thread, what took effect is
  // handed to RunObservers::realtime (printed, published) before any command, and with
  // ThreadPlacement::require a refused setting of any thread ends the run with none written.
  void release_after_setup(int started) {
    if (!lockstep_) {
      // acquire: pairs with each thread's release increment, after its report (or the fast
      // thread's setup error) was written; every thread started says so once, first thing.
      while (ready_.load(std::memory_order_acquire) < started) {
        std::this_thread::sleep_for(std::chrono::microseconds(100));
      }
      RealtimeReport all;
      append(all, slow_report_);
      append(all, telemetry_report_);
      append(all, fast_report_);
      if (c_.threads.require && !all.not_applied.empty() && start_error_.empty()) {
        std::string what = "real-time setup required, refused:";
        for (const std::string& n : all.not_applied) what += " " + n + ";";
        start_error_ = what;
        refused_ = true;  // read after the join
        abort_ = true;
      } else if (observers_.realtime && start_error_.empty()) {
        (void)observed_.realtime.call([&] { observers_.realtime(all); });
      }
    }
    go_.store(true, std::memory_order_release);  // release: abort_ and start_error_ before it
  }

  // A thread of the run, or none (and the run ends before its first tick) if it cannot start.
  template <typename F>
  std::thread start(const char* name, ThreadRole role, F&& body) {
    if (!start_error_.empty()) return {};
    try {
      if (c_.test.fail_thread == role) throw std::system_error(EAGAIN, std::generic_category(), "injected by a test");
      return std::thread(std::forward<F>(body));
    } catch (const std::system_error& e) {
      start_error_ = std::string("could not start the ") + name + " thread: " + e.what();
    }
    end_fast_from_rt();  // the threads already started then end
    return {};
  }

  // The slow thread: batches of records -> the law's learning -> publish. A learner that
  // throws (bad_alloc included) stops learning and keeps draining the ring; the fast thread
  // sees learner_failed_ and freezes compensation on the last snapshot (degraded).
  void learner_loop() {
    if (!lockstep_) slow_report_ = apply_realtime_to_this_thread(c_.threads.slow, "learner thread");
    ready_.fetch_add(1, std::memory_order_release);  // release: the report before it
    std::optional<BatchLearner<Law>> learner;
    (void)learning_.call([&] { learner.emplace(law_, initial_); });
    std::vector<typename Law::Sample> batch;
    (void)learning_.call([&] { batch.reserve(c_.schedule.batch_ticks); });
    if (learning_.failed) learner_failed_.store(true, std::memory_order_release);
    std::uint64_t expected = 0;
    bool broken = false;
    for (;;) {
      // Real time: once the fast loop has ended, what is left would only activate after the
      // end. Lockstep learns every batch, to end with the reference's model.
      // acquire: pairs with the fast thread's release store; read before the pop, so an empty
      // ring after a done flag really is the end.
      const bool done = fast_done_.load(std::memory_order_acquire);
      if (!lockstep_ && done) break;
      const std::optional<Record> r = learner_ring_->try_pop();
      if (!r) {
        if (done) break;
        // Lockstep runs as fast as it can; in real time the learner sleeps until the fast
        // thread rings at the end of a batch (the timeout only a safety net), leaving its core
        // (and, on a VM, the host) quiet for the fast thread and the DDS I/O thread.
        if (lockstep_) {
          std::this_thread::yield();
        } else {
          (void)learner_bell_.wait(bell_timeout_ns_);
        }
        continue;
      }
      if (learning_.failed || r->tick >= c_.loop.ticks) continue;  // drained, not learnt
      // Batches whose last tick never came (skipped after an overrun, or dropped) are published
      // with what they have, so that the publishes stay the schedule's, one per batch in order.
      while (batch_end_ < r->tick) {
        if (schedule_.publishes(batch_end_)) {
          const bool ok = learning_.call([&] { learn_and_publish(*learner, batch, broken, batch_end_); });
          if (!ok) learner_failed_.store(true, std::memory_order_release);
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
        if (!ok) learner_failed_.store(true, std::memory_order_release);  // release: the error before the flag
      }
      batch.clear();
      broken = false;
      batch_end_ += schedule_.batch_ticks();
    }
    if (learner) result_.final_model = learner->model();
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
    while ((slot = buffer_.write_slot(std::chrono::milliseconds(100))) == nullptr) {
      ++result_.publish_timeouts;
      if (fast_done_.load(std::memory_order_acquire)) return;  // acquire: as above; the reader is gone
    }
    slot->model = learner.model();
    slot->version = learner.version();
    slot->activation_tick = activation_tick;
    buffer_.publish();
    ActivationLog* log = c_.test.activation_log;
    if (log != nullptr && result_.snapshots_published < log->published_ns.size()) {
      log->published_ns[result_.snapshots_published] = now_ns();
    }
    ++result_.snapshots_published;
  }

  // The telemetry thread: the fast thread's events, interval statistics and records, to the
  // observers. An observer that throws is not called again (its error in the result).
  void telemetry_loop() {
    if (!lockstep_) telemetry_report_ = apply_realtime_to_this_thread(c_.threads.slow, "telemetry thread");
    ready_.fetch_add(1, std::memory_order_release);  // release: the report before it
    for (;;) {
      const bool done = fast_done_.load(std::memory_order_acquire);  // before the pop, as above
      if (drain_events(*events_, result_, observers_, observed_.events)) continue;
      if (const std::optional<IntervalStats> s = stats_ring_->try_pop()) {
        if (observers_.stats) (void)observed_.stats.call([&] { observers_.stats(*s); });
        continue;
      }
      const std::optional<Record> r = sink_ ? telemetry_ring_->try_pop() : std::nullopt;
      if (r) {
        (void)observed_.records.call([&] { sink_(*r); });
        continue;
      }
      if (done) break;
      // Real time: until the fast thread rings, at the end of a batch (a trip's events reach
      // the observers within a batch; the stop itself is the fast thread's). Lockstep, whose
      // fast thread waits when a ring is full: a short poll, as it runs as fast as it can.
      if (lockstep_) {
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      } else {
        (void)telemetry_bell_.wait(bell_timeout_ns_);
      }
    }
    (void)drain_events(*events_, result_, observers_, observed_.events);
  }

  void fast_loop() {
    if (!lockstep_) {
      // the setup allocates (its report); nothing has been commanded yet if it fails
      try {
        fast_report_ = apply_realtime_to_this_thread(c_.threads.fast, "fast thread");
      } catch (const std::exception& e) {
        keep_message(start_error_, e.what());
        if (start_error_.empty()) start_error_ = "the fast thread's real-time setup failed";
        ready_.fetch_add(1, std::memory_order_release);  // release: the error before it
        end_fast_from_rt();
        return;
      }
    }
    ready_.fetch_add(1, std::memory_order_release);  // release: the report before it
    // Before tick 0, not yet real-time work: until the caller has the setup's report.
    while (!go_.load(std::memory_order_acquire)) std::this_thread::sleep_for(std::chrono::microseconds(50));
    if (abort_) {  // a required setting refused: not one command
      end_fast_from_rt();
      return;
    }
    Supervisor sup(c_.safety, c_.loop, events_.get(), control_);
    FastTick<Law> fast(law_, plant_, setpoints_, sup);
    const RunEnd end{c_.loop.ticks, tail_limit(c_)};
    const std::int64_t loop_start = now_ns();
    LoopStats& stats = result_.stats;
    std::int64_t deadline = first_deadline(c_.loop, loop_start, stats.start_shift_periods);
    std::uint32_t skipped = 0;  // ticks skipped just before this one
    UsageProbe usage(c_.test.fast_usage);
    // [rt-begin] the fast loop
    for (std::uint64_t t = 0;; ++t) {
      RunEnd::before_from_rt(t, c_.loop.ticks, sup);
      const bool in_run = t < c_.loop.ticks;
      const std::int64_t start = begin_tick_from_rt(t, deadline, stats, sup, usage);
      const Snapshot<Model>& active = buffer_.current_from_rt();
      fast.read_from_rt(t, in_run ? stats : *tail_stats_);
      Record record = fast.write_from_rt(fast.feedforward_from_rt(active.model), active.model, active.version);
      record.skipped_before = skipped;
      hand_on_from_rt(record);
      const std::int64_t end_ns = now_ns();
      if (in_run) {
        hash_.add(record.command.omega_ref_rad_s);
        stats.compute.record(end_ns - start);
        interval_->compute.record(end_ns - start);
      }
      usage.after_tick_from_rt(t, c_.loop.ticks);
      const bool over = end.after_from_rt(t, fast.plant_ended_from_rt(), sup);
      // (not after the last tick: ticks skipped after it would be counted but never come)
      skipped = lockstep_ || over ? 0 : overrun_policy_from_rt(t, end_ns, deadline, stats, sup);
      if (in_run) count_ticks_from_rt(t, skipped, over, stats);
      if (over) break;
      t += skipped;
    }
    // [rt-end]
    finish_fast_loop(sup, loop_start);
  }

  // Tick 0's deadline: one period from now, or LoopConfig::start_ns; when the setup outlasted
  // that, the first instant of its phase still to come, `shift` periods later.
  static std::int64_t first_deadline(const LoopConfig& loop, std::int64_t now, std::uint64_t& shift) noexcept {
    shift = 0;
    if (loop.start_ns <= 0) return now + loop.period_ns;
    if (loop.start_ns > now) return loop.start_ns;
    shift = static_cast<std::uint64_t>((now - loop.start_ns) / loop.period_ns) + 1;
    return loop.start_ns + static_cast<std::int64_t>(shift) * loop.period_ns;
  }

  // [rt-begin] the fast loop's start of a tick
  // Lockstep: waits for the snapshot due at t. Real time: sleeps to the tick's deadline, records
  // the wake-up and takes the snapshots due. Returns the tick's start.
  std::int64_t begin_tick_from_rt(std::uint64_t t, std::int64_t deadline, LoopStats& stats, Supervisor& sup,
                                  UsageProbe& usage) noexcept {
    const bool in_run = t < c_.loop.ticks;
    if (lockstep_) {
      if (in_run && sup.running() && !frozen_) take_in_lockstep_from_rt(t, stats, sup);
      return now_ns();
    }
    usage.before_sleep_from_rt(t, c_.loop.ticks, deadline);
    sleep_until_ns(deadline);
    const std::int64_t start = now_ns();
    if (in_run) {
      stats.wake_latency.record(start - deadline);
      interval_->wake.record(start - deadline);
    }
    take_in_real_time_from_rt(t, stats, sup);
    return start;
  }
  // [rt-end]

  // [rt-begin] the fast loop's count of the run's ticks
  // The run's ticks gone by after tick t count the ones skipped after it, at the run's end as in
  // its middle; an interval of the live statistics ends at each multiple of stats_every_ they
  // reach or skip past, and at the run's end.
  void count_ticks_from_rt(std::uint64_t t, std::uint32_t skipped, bool over, LoopStats& stats) noexcept {
    const std::uint64_t gone = t + 1 + skipped < c_.loop.ticks ? t + 1 + skipped : c_.loop.ticks;
    stats.ticks = gone;
    if (observers_.stats && (gone / stats_every_ > t / stats_every_ || gone == c_.loop.ticks || over)) {
      end_interval_from_rt(gone, stats);
    }
  }
  // [rt-end]

  // [rt-begin] the fast loop's overrun policy
  // A tick that ended after the next deadline skips to the first deadline still ahead; the
  // skipped ticks are counted (logical time goes on counting periods) and the next record says
  // how many. Returns them; moves `deadline` to the next tick's.
  std::uint32_t overrun_policy_from_rt(std::uint64_t t, std::int64_t end_ns, std::int64_t& deadline, LoopStats& stats,
                                       Supervisor& sup) noexcept {
    std::uint32_t skipped = 0;
    deadline += c_.loop.period_ns;
    const bool overran = end_ns > deadline;
    if (overran) ++stats.overruns;
    if (overran && !c_.test.catch_up_after_overruns) {  // (catching up: a test's old policy, TestHooks)
      const std::int64_t behind = (end_ns - deadline) / c_.loop.period_ns + 1;
      deadline += behind * c_.loop.period_ns;
      skipped = static_cast<std::uint32_t>(behind);
      // the run's statistics count the skipped ticks of the run, not of the stop after it
      const std::uint64_t first = t + 1;
      if (first < c_.loop.ticks) {
        const std::uint64_t left = c_.loop.ticks - first;
        stats.skipped_ticks += static_cast<std::uint64_t>(behind) < left ? static_cast<std::uint64_t>(behind) : left;
      }
    }
    sup.overrun_from_rt(t, overran, skipped);
    return skipped;
  }
  // [rt-end]

  void finish_fast_loop(const Supervisor& sup, std::int64_t loop_start) {
    LoopStats& stats = result_.stats;
    stats.loop_wall_ns = now_ns() - loop_start;
    finish_result(result_, sup, c_.loop.ticks, *events_);
    // Snapshots due within the run that never arrived in time to be applied are late too.
    const std::uint64_t due = schedule_.activations();
    if (!result_.ended_early && !frozen_ && due > stats.snapshots_applied) {
      stats.late_snapshots += due - stats.snapshots_applied;
    }
    end_fast_from_rt();
  }

  // [rt-begin] the fast loop's snapshot and record exchange
  // Lockstep: at an activation tick, wait for that snapshot (simulation, not real time). A
  // learner that failed freezes compensation; one that does not answer within the lockstep
  // timeout fails the run (StopCause::kTimeout).
  void take_in_lockstep_from_rt(std::uint64_t t, LoopStats& stats, Supervisor& sup) noexcept {
    if (!schedule_.activates_at(t)) return;
    if (buffer_.peek_from_rt() == nullptr) {
      ++stats.lockstep_waits;
      const std::int64_t give_up = now_ns() + static_cast<std::int64_t>(c_.safety.lockstep_timeout_s * 1e9);
      while (buffer_.peek_from_rt() == nullptr) {
        // acquire: pairs with the learner's release store, after its error was kept
        if (learner_failed_.load(std::memory_order_acquire)) {
          freeze_from_rt(t, sup, 1.0);
          return;
        }
        if (now_ns() > give_up) {
          sup.trip_from_rt(t, StopCause::kTimeout, c_.safety.lockstep_timeout_s);
          frozen_ = true;
          return;
        }
        std::this_thread::yield();
      }
    }
    // Logical time is the whole point of lockstep: a snapshot for another tick would be a
    // broken invariant, not a recoverable condition.
    if (buffer_.peek_from_rt()->activation_tick != t) std::abort();
    (void)buffer_.take_from_rt();
    ++stats.snapshots_applied;
  }

  // Real time: never wait; take a snapshot once its activation tick has come, late ones
  // counted. Not after the axis stopped running (compensation stays as it was for the stop),
  // nor once the learner failed or stalled beyond SafetyConfig::learner_stall_s (degraded).
  void take_in_real_time_from_rt(std::uint64_t t, LoopStats& stats, Supervisor& sup) noexcept {
    ActivationLog* log = c_.test.activation_log;
    if (log != nullptr && t < log->tick_check_ns.size()) log->tick_check_ns[t] = now_ns();
    if (frozen_ || !sup.running()) return;
    if (learner_failed_.load(std::memory_order_relaxed)) {
      freeze_from_rt(t, sup, 1.0);
      return;
    }
    if (t < c_.loop.ticks) due_ = schedule_.activations_through(t);
    const Snapshot<Model>* next = buffer_.peek_from_rt();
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
      (void)buffer_.take_from_rt();
      ++stats.snapshots_applied;
      applied_tick_ = t;
      if (delay > 0) {
        ++stats.late_snapshots;
        if (delay > stats.max_snapshot_delay_ticks) stats.max_snapshot_delay_ticks = delay;
      }
      next = buffer_.peek_from_rt();
    }
  }

  void freeze_from_rt(std::uint64_t t, Supervisor& sup, double why) noexcept {
    frozen_ = true;
    sup.learner_degraded_from_rt(t, why);
  }

  // The interval's statistics into the stats ring (dropped, never waited for, when the
  // telemetry thread lags 16 intervals), and a fresh interval. Bounded: three scans of the
  // histograms' fixed bins.
  void end_interval_from_rt(std::uint64_t ticks, const LoopStats& stats) noexcept {
    Interval& iv = *interval_;
    IntervalStats s;
    s.ticks = ticks;
    s.interval_ticks = iv.compute.count();
    s.wake_p50_ns = iv.wake.quantile_ns(0.5);
    s.wake_p99_ns = iv.wake.quantile_ns(0.99);
    s.wake_max_ns = iv.wake.max_ns();
    s.compute_p50_ns = iv.compute.quantile_ns(0.5);
    s.compute_p99_ns = iv.compute.quantile_ns(0.99);
    s.compute_max_ns = iv.compute.max_ns();
    s.overruns = stats.overruns;
    s.skipped_ticks = stats.skipped_ticks;
    s.late_snapshots = stats.late_snapshots;
    s.sensor_misses = stats.sensor_misses;
    s.ring_overflows = learner_ring_->overflows() + telemetry_ring_->overflows();
    (void)stats_ring_->try_push(s);
    iv.wake.clear();
    iv.compute.clear();
  }

  void hand_on_from_rt(const Record& record) noexcept {
    if (lockstep_) {
      // Lockstep is for simulation, not real time: wait rather than drop a record.
      while (!learner_ring_->try_push(record)) std::this_thread::yield();
      if (sink_) {
        while (!telemetry_ring_->try_push(record)) std::this_thread::yield();
      }
      return;
    }
    (void)learner_ring_->try_push(record);
    if (sink_) (void)telemetry_ring_->try_push(record);
    // Once per batch, at the first tick run at or after its last (one may have been skipped);
    // the telemetry thread also at a tick that emitted an axis event, so that a burst of them
    // (a stop, ticks skipped) never fills the event ring while it sleeps.
    const std::uint64_t events = events_->pushed_by_producer();
    if (record.tick >= next_bell_tick_) {
      learner_bell_.ring_from_rt();
      telemetry_bell_.ring_from_rt();
      const std::uint64_t batch = c_.schedule.batch_ticks;
      next_bell_tick_ = (record.tick / batch + 1) * batch + batch - 1;
    } else if (events != events_rung_) {
      telemetry_bell_.ring_from_rt();
    }
    events_rung_ = events;
  }

  /// The fast loop has ended (or never began): the slow threads end once they have drained.
  void end_fast_from_rt() noexcept {
    // release: pairs with the acquire loads in the learner and telemetry threads, so they see
    // every record pushed before it.
    fast_done_.store(true, std::memory_order_release);
    learner_bell_.ring_from_rt();
    telemetry_bell_.ring_from_rt();
  }
  // [rt-end]

  PlantIo& plant_;
  SetpointSource& setpoints_;
  const Law& law_;
  const Model& initial_;
  const RuntimeConfig& c_;
  // The current live-statistics interval, written by the fast thread only.
  struct Interval {
    LatencyHistogram wake;
    LatencyHistogram compute;
  };

  const RecordSink<typename Law::Sample>& sink_;
  const ObserversOf<Law>& observers_;
  AxisControl* control_;
  const std::uint64_t stats_every_;
  const bool lockstep_;
  const ActivationSchedule schedule_;
  ResultOf<Law> result_;
  SnapshotBuffer<Snapshot<Model>, kSnapshotSlots> buffer_;
  std::unique_ptr<Ring> learner_ring_;
  std::unique_ptr<Ring> telemetry_ring_;
  std::unique_ptr<StatsRing> stats_ring_;
  std::unique_ptr<EventRing> events_;
  std::unique_ptr<Interval> interval_;
  std::unique_ptr<LoopStats> tail_stats_ = std::make_unique<LoopStats>();  // the stop's ticks after the run's last
  // Real time: the slow threads sleep on these; the fast thread rings both once per batch.
  Doorbell learner_bell_;
  Doorbell telemetry_bell_;
  std::uint64_t next_bell_tick_ = c_.schedule.batch_ticks - 1;  // the fast thread's
  std::uint64_t events_rung_ = 0;                               // events pushed at the last ring: the fast thread's
  // A safety net only: two batches' time (a skipped tick rings at the next one run).
  const std::int64_t bell_timeout_ns_ = 2 * static_cast<std::int64_t>(c_.schedule.batch_ticks) * c_.loop.period_ns;
  // release by the fast thread at its end, acquire by the others
  alignas(kFalseSharingRange) std::atomic<bool> fast_done_{false};
  // release by the learner once its error is kept
  alignas(kFalseSharingRange) std::atomic<bool> learner_failed_{false};
  ObserverFault learning_;        // the learner thread's
  ObserverFaults observed_;       // the telemetry thread's: records, stats, events
  ObserverFault snapshot_fault_;  // the learner thread's: the snapshots observer
  std::string start_error_;       // a thread that could not start (set before the others run)
  bool refused_ = false;          // a required real-time setting was refused (written before go_)
  bool abort_ = false;            // the fast thread ends before tick 0 (written before go_)
  // Each thread's release increment once its real-time report is written; the caller's release
  // store once it has the reports, before which the fast thread runs no tick.
  alignas(kFalseSharingRange) std::atomic<int> ready_{0};
  alignas(kFalseSharingRange) std::atomic<bool> go_{false};
  bool frozen_ = false;             // the fast thread's: compensation frozen (degraded)
  std::uint64_t due_ = 0;           // the fast thread's: activations due so far (kRealtime)
  std::uint64_t applied_tick_ = 0;  // the fast thread's: the tick the last snapshot was applied
  std::uint64_t batch_end_;         // the learner's: the last tick of the batch it is filling
  RealtimeReport fast_report_;
  RealtimeReport slow_report_;
  RealtimeReport telemetry_report_;
  CommandHash hash_;
};

}  // namespace ehlc::rt::detail
