// Internal to the runtime: the four modes of run() (runtime.h describes them).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <deque>
#include <memory>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

#include "ehlc/rt/activation.h"
#include "ehlc/rt/boundary.h"
#include "ehlc/rt/clock.h"
#include "ehlc/rt/command_hash.h"
#include "ehlc/rt/config.h"
#include "ehlc/rt/detail/fast_tick.h"
#include "ehlc/rt/result.h"
#include "ehlc/rt/snapshot_buffer.h"
#include "ehlc/rt/spsc_ring.h"

namespace ehlc::rt::detail {

template <typename Model>
struct Snapshot {
  Model model;
  std::uint64_t version = 0;
  std::uint64_t activation_tick = 0;
};

template <control::ControlLaw Law>
using ResultOf = RunResult<typename Law::Model>;

template <control::ControlLaw Law>
using ObserversOf = RunObservers<typename Law::Sample, typename Law::Model>;

/// Ticks per live-statistics interval (LoopConfig::stats_every_ticks; 0: one second's worth).
inline std::uint64_t stats_interval(const LoopConfig& loop) noexcept {
  if (loop.stats_every_ticks > 0) return loop.stats_every_ticks;
  const std::int64_t per_second = 1'000'000'000 / loop.period_ns;
  return per_second > 0 ? static_cast<std::uint64_t>(per_second) : 1;
}

// ---- kSingleThread: the reference execution ----
template <control::ControlLaw Law>
ResultOf<Law> run_single(PlantIo& plant, SetpointSource& setpoints, const Law& law, const typename Law::Model& initial,
                         const RuntimeConfig& c, const ObserversOf<Law>& observers) {
  const auto& sink = observers.records;
  using Model = typename Law::Model;
  ResultOf<Law> result(initial);
  const ActivationSchedule schedule(c.schedule, c.loop.ticks);
  FastTick<Law> fast(law, plant, setpoints);
  BatchLearner<Law> learner(law, initial);
  Model active = initial;
  std::uint64_t active_version = 0;
  std::deque<Snapshot<Model>> pending;
  std::vector<typename Law::Sample> batch;
  batch.reserve(c.schedule.batch_ticks);
  CommandHash hash;
  for (std::uint64_t t = 0; t < c.loop.ticks; ++t) {
    while (!pending.empty() && pending.front().activation_tick == t) {
      active = pending.front().model;
      active_version = pending.front().version;
      pending.pop_front();
      ++result.stats.snapshots_applied;
    }
    const std::int64_t start = now_ns();
    fast.read_from_rt(t, result.stats);
    const auto record = fast.write_from_rt(fast.feedforward_from_rt(active), active_version);
    result.stats.compute.record(now_ns() - start);
    hash.add(record.command.omega_ref_rad_s);
    if (sink) sink(record);
    if (fast.plant_ended_from_rt()) {
      result.ended_early = true;
      result.stats.ticks = t + 1;
      break;
    }
    if (schedule.samples(t)) batch.push_back(record.sample);
    if (schedule.ends_batch(t)) {
      if (schedule.publishes(t)) {
        const bool accepted = learner.learn(batch);
        if (!accepted) ++result.snapshots_rejected;
        pending.push_back({learner.model(), learner.version(), schedule.activation_tick(t)});
        if (observers.snapshots) {
          observers.snapshots({learner.version(), schedule.activation_tick(t), accepted}, learner.model());
        }
        ++result.snapshots_published;
      }
      batch.clear();
    }
  }
  if (!result.ended_early) result.stats.ticks = c.loop.ticks;
  result.command_hash = hash.value();
  result.final_model = learner.model();
  return result;
}

// ---- kLegacy: the serial cycle (config.h, SerialCycle) ----
// Cycle k spans ticks [kB, (k+1)B). Its first tick acquires the frame F_k; the computation on
// F_k, in the paper's order (learn from F_k's sample, infer the compensation from F_k,
// extrapolate it, add the regulator), takes the cycle and its command acts from the next
// cycle's first tick. Until the first computation ends the command is zero, or the regulator
// alone when it runs every tick.
template <control::ControlLaw Law>
class SerialRun {
 public:
  using Sample = typename Law::Sample;

  SerialRun(PlantIo& plant, SetpointSource& setpoints, const Law& law, const typename Law::Model& initial,
            const RuntimeConfig& c)
      : law_(law), c_(c), schedule_(c.schedule, c.loop.ticks), fast_(law, plant, setpoints), learner_(law, initial) {
    batch_.reserve(c.schedule.batch_ticks);
  }

  ResultOf<Law> run(const ObserversOf<Law>& observers) && {
    const auto& sink = observers.records;
    ResultOf<Law> result(learner_.model());
    CommandHash hash;
    for (std::uint64_t t = 0; t < c_.loop.ticks; ++t) {
      const std::int64_t start = now_ns();
      fast_.read_from_rt(t, result.stats);
      if (schedule_.starts_batch(t)) end_cycle(t, result, observers);
      const auto record = c_.serial.regulator_every_tick ? fast_.write_from_rt(applied_, learner_.version())
                                                         : fast_.write_held_from_rt(held_, learner_.version());
      if (schedule_.starts_batch(t)) {
        cycle_start_ = fast_.input();  // the acquisition the next computation works on
        have_cycle_start_ = true;
      }
      result.stats.compute.record(now_ns() - start);
      hash.add(record.command.omega_ref_rad_s);
      if (sink) sink(record);
      if (fast_.plant_ended_from_rt()) {
        result.ended_early = true;
        result.stats.ticks = t + 1;
        break;
      }
      if (schedule_.samples(t)) batch_.push_back(record.sample);
    }
    if (!result.ended_early) result.stats.ticks = c_.loop.ticks;
    result.command_hash = hash.value();
    result.final_model = learner_.model();
    return result;
  }

 private:
  // At tick t, the first of a cycle: the computation begun one cycle ago on cycle_start_ ends.
  void end_cycle(std::uint64_t t, ResultOf<Law>& result, const ObserversOf<Law>& observers) {
    if (!batch_.empty() && schedule_.learns(t - 1)) {
      const bool accepted = learner_.learn(batch_);
      if (!accepted) ++result.snapshots_rejected;
      ++result.snapshots_published;
      ++result.stats.snapshots_applied;
      if (observers.snapshots) observers.snapshots({learner_.version(), t, accepted}, learner_.model());
    }
    batch_.clear();
    if (!have_cycle_start_) return;
    control::TickInput past = cycle_start_;
    past.tick = t;  // the law decides whether it compensates now, on the cycle's data
    const control::Feedforward ff = law_.feedforward_from_rt(past, learner_.model());
    applied_ = control::Feedforward{};
    applied_.null_weight = ff.null_weight;
    if (ff.defined) {
      const double previous = had_feedforward_ ? c_cur_ : ff.value;  // no extrapolation from nothing
      c_cur_ = ff.value;
      applied_ = {c_cur_ + c_.serial.extrapolation_gain * (c_cur_ - previous), ff.null_weight, true};
    }
    had_feedforward_ = ff.defined;
    if (!c_.serial.regulator_every_tick) held_ = law_.command_from_rt(past, applied_);
  }

  const Law& law_;
  const RuntimeConfig& c_;
  const ActivationSchedule schedule_;
  FastTick<Law> fast_;
  BatchLearner<Law> learner_;
  std::vector<Sample> batch_;
  control::Feedforward applied_;      // the extrapolated feedforward of the current cycle
  control::LawStep<Sample> held_{};   // the cycle's whole step (regulator once per cycle)
  control::TickInput cycle_start_{};  // the acquisition the running computation works on
  bool have_cycle_start_ = false;
  bool had_feedforward_ = false;
  double c_cur_ = 0.0;
};

// ---- kLockstep and kRealtime: two threads (three with a sink) ----
template <control::ControlLaw Law>
class ThreadedRun {
 public:
  using Model = typename Law::Model;
  using Record = TickRecord<typename Law::Sample>;
  using Ring = SpscRing<Record, kRingCapacity>;
  using StatsRing = SpscRing<IntervalStats, 16>;

  ThreadedRun(PlantIo& plant, SetpointSource& setpoints, const Law& law, const Model& initial, const RuntimeConfig& c,
              const ObserversOf<Law>& observers)
      : plant_(plant),
        setpoints_(setpoints),
        law_(law),
        initial_(initial),
        c_(c),
        sink_(observers.records),
        observers_(observers),
        stats_every_(stats_interval(c.loop)),
        lockstep_(c.loop.mode == Mode::kLockstep),
        schedule_(c.schedule, c.loop.ticks),
        result_(initial),
        buffer_(Snapshot<Model>{initial, 0, 0}),
        learner_ring_(std::make_unique<Ring>()),
        telemetry_ring_(std::make_unique<Ring>()),
        stats_ring_(std::make_unique<StatsRing>()),
        interval_(std::make_unique<Interval>()) {}

  ResultOf<Law> run() && {
    std::thread slow([this] { learner_loop(); });
    std::thread telemetry;
    if (sink_ || observers_.stats) telemetry = std::thread([this] { telemetry_loop(); });
    std::thread fast([this] { fast_loop(); });
    fast.join();
    slow.join();
    if (telemetry.joinable()) telemetry.join();
    append(result_.realtime, slow_report_);
    append(result_.realtime, fast_report_);
    result_.command_hash = hash_.value();
    result_.learner_ring_overflows = learner_ring_->overflows();
    result_.telemetry_ring_overflows = telemetry_ring_->overflows();
    return std::move(result_);
  }

 private:
  static void append(RealtimeReport& to, const RealtimeReport& from) {
    to.applied.insert(to.applied.end(), from.applied.begin(), from.applied.end());
    to.not_applied.insert(to.not_applied.end(), from.not_applied.begin(), from.not_applied.end());
  }

  // The slow thread: batches of records -> the law's learning -> publish.
  void learner_loop() {
    if (!lockstep_) slow_report_ = apply_realtime_to_this_thread(c_.threads.slow, "learner thread");
    BatchLearner<Law> learner(law_, initial_);
    std::vector<typename Law::Sample> batch;
    batch.reserve(c_.schedule.batch_ticks);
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
        // Lockstep runs as fast as it can; in real time the learner sleeps rather than spin,
        // leaving its core (and, on a VM, the host) quiet for the fast thread.
        if (lockstep_) {
          std::this_thread::yield();
        } else {
          std::this_thread::sleep_for(std::chrono::microseconds(500));
        }
        continue;
      }
      broken = broken || r->tick != expected;  // a record was dropped (ring overflow)
      expected = r->tick + 1;
      if (schedule_.samples(r->tick)) batch.push_back(r->sample);
      if (!schedule_.ends_batch(r->tick)) continue;
      if (schedule_.publishes(r->tick)) {
        if (c_.test.learner_delay.count() > 0) std::this_thread::sleep_for(c_.test.learner_delay);
        const bool accepted = !broken && learner.learn(batch);
        if (!accepted) ++result_.snapshots_rejected;
        if (observers_.snapshots) {
          observers_.snapshots({learner.version(), schedule_.activation_tick(r->tick), accepted}, learner.model());
        }
        publish(learner, schedule_.activation_tick(r->tick));
      }
      batch.clear();
      broken = false;
    }
    result_.final_model = learner.model();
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

  void telemetry_loop() {
    for (;;) {
      const bool done = fast_done_.load(std::memory_order_acquire);  // before the pop, as above
      if (const std::optional<IntervalStats> s = stats_ring_->try_pop()) {
        if (observers_.stats) observers_.stats(*s);
        continue;
      }
      const std::optional<Record> r = sink_ ? telemetry_ring_->try_pop() : std::nullopt;
      if (r) {
        sink_(*r);
        continue;
      }
      if (done) break;
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  }

  void fast_loop() {
    if (!lockstep_) fast_report_ = apply_realtime_to_this_thread(c_.threads.fast, "fast thread");
    FastTick<Law> fast(law_, plant_, setpoints_);
    const std::int64_t loop_start = now_ns();
    LoopStats& stats = result_.stats;
    std::uint64_t ticks_run = 0;
    std::int64_t deadline = c_.loop.start_ns > 0 ? c_.loop.start_ns : now_ns() + c_.loop.period_ns;
    // [rt-begin] the fast loop
    for (std::uint64_t t = 0; t < c_.loop.ticks; ++t) {
      std::int64_t start = 0;
      if (lockstep_) {
        take_in_lockstep_from_rt(t, stats);
        start = now_ns();
      } else {
        sleep_until_ns(deadline);
        start = now_ns();
        stats.wake_latency.record(start - deadline);
        interval_->wake.record(start - deadline);
        take_in_real_time_from_rt(t, stats);
      }
      const Snapshot<Model>& active = buffer_.current_from_rt();
      fast.read_from_rt(t, stats);
      const Record record = fast.write_from_rt(fast.feedforward_from_rt(active.model), active.version);
      hand_on_from_rt(record);
      hash_.add(record.command.omega_ref_rad_s);
      const std::int64_t end = now_ns();
      stats.compute.record(end - start);
      interval_->compute.record(end - start);
      if (!lockstep_) {
        if (end > deadline + c_.loop.period_ns) ++stats.overruns;
        deadline += c_.loop.period_ns;
      }
      const bool ended = fast.plant_ended_from_rt();
      if (observers_.stats && ((t + 1) % stats_every_ == 0 || t + 1 == c_.loop.ticks || ended)) {
        end_interval_from_rt(t + 1, stats);
      }
      ticks_run = t + 1;
      if (ended) {
        result_.ended_early = true;
        break;
      }
    }
    // [rt-end]
    stats.ticks = ticks_run;
    stats.loop_wall_ns = now_ns() - loop_start;
    // Snapshots due within the run that never arrived in time to be applied are late too.
    const std::uint64_t due = schedule_.activations();
    if (!result_.ended_early && due > stats.snapshots_applied) stats.late_snapshots += due - stats.snapshots_applied;
    // release: pairs with the acquire loads in the learner and telemetry threads, so they see
    // every record pushed before it.
    fast_done_.store(true, std::memory_order_release);
  }

  // [rt-begin] the fast loop's snapshot and record exchange
  // Lockstep: at an activation tick, wait for that snapshot (simulation, not real time).
  void take_in_lockstep_from_rt(std::uint64_t t, LoopStats& stats) noexcept {
    if (!schedule_.activates_at(t)) return;
    if (buffer_.peek_from_rt() == nullptr) {
      ++stats.lockstep_waits;
      while (buffer_.peek_from_rt() == nullptr) std::this_thread::yield();
    }
    // Logical time is the whole point of lockstep: a snapshot for another tick would be a
    // broken invariant, not a recoverable condition.
    if (buffer_.peek_from_rt()->activation_tick != t) std::abort();
    (void)buffer_.take_from_rt();
    ++stats.snapshots_applied;
  }

  // Real time: never wait; take a snapshot once its activation tick has come, late ones counted.
  void take_in_real_time_from_rt(std::uint64_t t, LoopStats& stats) noexcept {
    ActivationLog* log = c_.test.activation_log;
    if (log != nullptr && t < log->tick_check_ns.size()) log->tick_check_ns[t] = now_ns();
    const Snapshot<Model>* next = buffer_.peek_from_rt();
    if (next == nullptr || next->activation_tick > t) return;
    const std::uint64_t delay = t - next->activation_tick;
    if (log != nullptr && log->applied_count < log->applied.size()) {
      log->applied[log->applied_count++] = {next->version, next->activation_tick, t};
    }
    (void)buffer_.take_from_rt();
    ++stats.snapshots_applied;
    if (delay > 0) {
      ++stats.late_snapshots;
      if (delay > stats.max_snapshot_delay_ticks) stats.max_snapshot_delay_ticks = delay;
    }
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
  const std::uint64_t stats_every_;
  const bool lockstep_;
  const ActivationSchedule schedule_;
  ResultOf<Law> result_;
  SnapshotBuffer<Snapshot<Model>> buffer_;
  std::unique_ptr<Ring> learner_ring_;
  std::unique_ptr<Ring> telemetry_ring_;
  std::unique_ptr<StatsRing> stats_ring_;
  std::unique_ptr<Interval> interval_;
  std::atomic<bool> fast_done_{false};  // release by the fast thread at its end, acquire by the others
  RealtimeReport fast_report_;
  RealtimeReport slow_report_;
  CommandHash hash_;
};

}  // namespace ehlc::rt::detail

namespace ehlc::rt {

template <control::ControlLaw Law>
RunResult<typename Law::Model> run(PlantIo& plant, SetpointSource& setpoints, const Law& law,
                                   const typename Law::Model& initial, const RuntimeConfig& config,
                                   const RunObservers<typename Law::Sample, typename Law::Model>& observers) {
  validate(config);
  law.check(initial);
  switch (config.loop.mode) {
    case Mode::kSingleThread: return detail::run_single(plant, setpoints, law, initial, config, observers);
    case Mode::kLegacy: return detail::SerialRun<Law>(plant, setpoints, law, initial, config).run(observers);
    case Mode::kLockstep:
    case Mode::kRealtime: return detail::ThreadedRun<Law>(plant, setpoints, law, initial, config, observers).run();
  }
  throw std::invalid_argument("unknown runtime mode");
}

template <control::ControlLaw Law>
RunResult<typename Law::Model> run(PlantIo& plant, SetpointSource& setpoints, const Law& law,
                                   const typename Law::Model& initial, const RuntimeConfig& config,
                                   const RecordSink<typename Law::Sample>& sink) {
  return run(plant, setpoints, law, initial, config,
             RunObservers<typename Law::Sample, typename Law::Model>{sink, {}, {}});
}

}  // namespace ehlc::rt
