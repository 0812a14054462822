// Internal to the runtime: the fast thread of kLockstep and kRealtime (threaded_run.h): its
// real-time setup and wait for the go, then one tick per period (FastTick, fast_tick.h) with the
// active snapshot (snapshot_intake.h), each record handed on to the learner and telemetry
// (threaded_channels.h), the overrun policy, and the live statistics' intervals.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <exception>
#include <memory>
#include <thread>

#include "ehlc/control/law.h"
#include "ehlc/rt/activation.h"
#include "ehlc/rt/boundary.h"
#include "ehlc/rt/clock.h"
#include "ehlc/rt/command_hash.h"
#include "ehlc/rt/config.h"
#include "ehlc/rt/detail/fast_tick.h"
#include "ehlc/rt/detail/run_common.h"
#include "ehlc/rt/detail/snapshot_intake.h"
#include "ehlc/rt/detail/supervisor.h"
#include "ehlc/rt/detail/threaded_channels.h"
#include "ehlc/rt/loop_stats.h"
#include "ehlc/rt/realtime_setup.h"
#include "ehlc/rt/result.h"
#include "ehlc/rt/safety.h"

namespace ehlc::rt::detail {

template <control::ControlLaw Law>
class FastLoop {
 public:
  using Model = typename Law::Model;
  using Record = TickRecord<typename Law::Sample>;

  FastLoop(PlantIo& plant, SetpointSource& setpoints, const Law& law, const RuntimeConfig& c,
           const ObserversOf<Law>& observers, AxisControl* control, const ActivationSchedule& schedule,
           ThreadedChannels<Law>& ch, ResultOf<Law>& result)
      : plant_(plant),
        setpoints_(setpoints),
        law_(law),
        c_(c),
        sink_(observers.records),
        observers_(observers),
        control_(control),
        stats_every_(stats_interval(c.loop)),
        lockstep_(c.loop.mode == Mode::kLockstep),
        schedule_(schedule),
        ch_(ch),
        result_(result),
        intake_(c, schedule, ch),
        interval_(std::make_unique<Interval>()) {}

  void loop() {
    if (!lockstep_) {
      // the setup allocates (its report); nothing has been commanded yet if it fails
      try {
        report_ = apply_realtime_to_this_thread(c_.threads.fast, "fast thread");
      } catch (const std::exception& e) {
        keep_message(ch_.startup.error, e.what());
        if (ch_.startup.error.empty()) ch_.startup.error = "the fast thread's real-time setup failed";
        ch_.startup.ready.fetch_add(1, std::memory_order_release);  // release: the error before it
        ch_.end_fast_from_rt();
        return;
      }
    }
    ch_.startup.ready.fetch_add(1, std::memory_order_release);  // release: the report before it
    // Before tick 0, not yet real-time work: until the caller has the setup's report.
    while (!ch_.startup.go.load(std::memory_order_acquire)) std::this_thread::sleep_for(std::chrono::microseconds(50));
    if (ch_.startup.abort) {  // a required setting refused: not one command
      ch_.end_fast_from_rt();
      return;
    }
    Supervisor sup(c_.safety, c_.loop, ch_.events.get(), control_);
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
      const std::int64_t start = begin_tick_from_rt(t, deadline, stats, sup, usage);  // may re-phase `deadline`
      const Snapshot<Model>& active = intake_.active_from_rt();
      fast.read_from_rt(t, in_run ? stats : *tail_stats_);
      Record& record = claim_from_rt();
      fast.write_from_rt(fast.feedforward_from_rt(active.model), active.model, active.version, record);
      record.skipped_before = skipped;
      const double command = record.command.omega_ref_rad_s;
      hand_on_from_rt(record);  // the learner's from here
      const std::int64_t end_ns = now_ns();
      if (in_run) {
        hash_.add(command);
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

  /// This thread's real-time setup (read once it said it is ready, or after the join).
  [[nodiscard]] const RealtimeReport& report() const noexcept { return report_; }
  /// The hash of the run's commands (read after the join).
  [[nodiscard]] std::uint64_t command_hash() const noexcept { return hash_.value(); }

 private:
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
  // Lockstep: waits for the snapshot due at t. Real time: sleeps to the tick's deadline (or, with
  // a plant that says so, to its frame's arrival before it), records the wake-up after the
  // instant it was due and takes the snapshots due. Returns the tick's start.
  std::int64_t begin_tick_from_rt(std::uint64_t t, std::int64_t& deadline, LoopStats& stats, Supervisor& sup,
                                  UsageProbe& usage) noexcept {
    const bool in_run = t < c_.loop.ticks;
    if (lockstep_) {
      if (in_run && sup.running() && !intake_.frozen()) intake_.take_in_lockstep_from_rt(t, stats, sup);
      return now_ns();
    }
    usage.before_sleep_from_rt(t, c_.loop.ticks, deadline);
    // The tick's index on the schedule from start_ns: tick 0 may have come periods after it.
    const std::int64_t due = plant_.wait_from_rt(t + stats.start_shift_periods, deadline);
    const std::int64_t start = now_ns();
    if (in_run) {
      if (due < deadline) ++stats.arrival_ticks;  // due on its frame's arrival, before the deadline
      stats.wake_latency.record(start - due);
      interval_->wake.record(start - due);
    }
    // Following the plant's clock: this tick's deadline moves to its frame's arrival plus the
    // margin, so that the next one falls a period after it, whatever the two clocks' rates.
    if (due < deadline && c_.loop.follow_arrivals_ns > 0) deadline = due + c_.loop.follow_arrivals_ns;
    intake_.take_in_real_time_from_rt(t, stats, sup);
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
    finish_result(result_, sup, c_.loop.ticks, *ch_.events);
    // Snapshots due within the run that never arrived in time to be applied are late too.
    const std::uint64_t due = schedule_.activations();
    if (!result_.ended_early && !intake_.frozen() && due > stats.snapshots_applied) {
      stats.late_snapshots += due - stats.snapshots_applied;
    }
    ch_.end_fast_from_rt();
  }

  // [rt-begin] the fast loop's record exchange
  // The interval's statistics into the stats ring (dropped and counted, never waited for, when
  // the telemetry thread lags 16 intervals), the telemetry thread rung for it, and a fresh
  // interval. Rung per interval, not only per batch: with intervals shorter than a batch, 16
  // of them had to wait for the next batch's bell, and a telemetry thread 6 intervals late
  // dropped some (a 20-tick interval under TSan). Bounded: three scans of the histograms'
  // fixed bins.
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
    s.ring_overflows = ch_.learner_ring->overflows() + ch_.telemetry_ring->overflows();
    (void)ch_.stats_ring->try_push(s);
    if (!lockstep_) ch_.telemetry_bell.ring_from_rt();
    iv.wake.clear();
    iv.compute.clear();
  }

  // The last tick of the batch after the one of `tick`.
  [[nodiscard]] std::uint64_t next_batch_end(std::uint64_t tick) const noexcept {
    const std::uint64_t batch = c_.schedule.batch_ticks;
    return (tick / batch + 1) * batch + batch - 1;
  }

  // Where the tick's record is written: in place in the learner ring's next slot (record.h);
  // with the ring full, in a record of our own, dropped for the learner and counted. Lockstep
  // is for simulation, not real time: it waits for a slot rather than drop a record.
  Record& claim_from_rt() noexcept {
    claimed_ = ch_.learner_ring->try_claim();
    while (lockstep_ && claimed_ == nullptr) {
      ch_.learner_bell.ring_from_rt();
      std::this_thread::yield();
      claimed_ = ch_.learner_ring->try_claim();
    }
    return claimed_ != nullptr ? *claimed_ : *unclaimed_;
  }

  // The record written in claim_from_rt()'s slot: a copy to telemetry, then the slot to the learner.
  void hand_on_from_rt(const Record& record) noexcept {
    const std::uint64_t tick = record.tick;
    if (sink_) {
      if (lockstep_) {
        while (!ch_.telemetry_ring->try_push(record)) std::this_thread::yield();
      } else {
        (void)ch_.telemetry_ring->try_push(record);
      }
    }
    if (claimed_ != nullptr) ch_.learner_ring->publish();
    if (lockstep_) {
      if (tick >= next_bell_tick_) {
        ch_.learner_bell.ring_from_rt();
        next_bell_tick_ = next_batch_end(tick);
      }
      return;
    }
    // Once per batch, at the first tick run at or after its last (one may have been skipped);
    // the telemetry thread also at a tick that emitted an axis event, so that a burst of them
    // (a stop, ticks skipped) never fills the event ring while it sleeps.
    const std::uint64_t events = ch_.events->pushed_by_producer();
    if (tick >= next_bell_tick_) {
      ch_.learner_bell.ring_from_rt();
      ch_.telemetry_bell.ring_from_rt();
      next_bell_tick_ = next_batch_end(tick);
    } else if (events != events_rung_) {
      ch_.telemetry_bell.ring_from_rt();
    }
    events_rung_ = events;
  }
  // [rt-end]

  // The current live-statistics interval, written by the fast thread only.
  struct Interval {
    LatencyHistogram wake;
    LatencyHistogram compute;
  };

  PlantIo& plant_;
  SetpointSource& setpoints_;
  const Law& law_;
  const RuntimeConfig& c_;
  const RecordSink<typename Law::Sample>& sink_;
  const ObserversOf<Law>& observers_;
  AxisControl* control_;
  const std::uint64_t stats_every_;
  const bool lockstep_;
  const ActivationSchedule& schedule_;
  ThreadedChannels<Law>& ch_;
  ResultOf<Law>& result_;  // the fast thread's fields: the statistics, the stop, the events dropped
  SnapshotIntake<Law> intake_;
  std::unique_ptr<Interval> interval_;
  std::unique_ptr<LoopStats> tail_stats_ = std::make_unique<LoopStats>();  // the stop's ticks after the run's last
  Record* claimed_ = nullptr;                                              // this tick's slot in the learner ring
  std::unique_ptr<Record> unclaimed_ = std::make_unique<Record>();         // the record when the ring was full
  std::uint64_t next_bell_tick_ = c_.schedule.batch_ticks - 1;
  std::uint64_t events_rung_ = 0;  // events pushed at the last ring
  RealtimeReport report_;
  CommandHash hash_;
};

}  // namespace ehlc::rt::detail
