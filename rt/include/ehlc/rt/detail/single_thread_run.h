// Internal to the runtime: kSingleThread, the reference execution (runtime.h): the same tick and
// learning code as the threaded modes, in one thread, in order.
#pragma once

#include <cstdint>
#include <deque>
#include <memory>
#include <vector>

#include "ehlc/control/law.h"
#include "ehlc/rt/activation.h"
#include "ehlc/rt/boundary.h"
#include "ehlc/rt/clock.h"
#include "ehlc/rt/command_hash.h"
#include "ehlc/rt/config.h"
#include "ehlc/rt/detail/fast_tick.h"
#include "ehlc/rt/detail/run_common.h"
#include "ehlc/rt/detail/supervisor.h"
#include "ehlc/rt/loop_stats.h"
#include "ehlc/rt/safety.h"

namespace ehlc::rt::detail {

// ---- kSingleThread: the reference execution ----
// kSingleThread: the batch ending at t learnt at once, its snapshot pending until its tick; a
// learner that throws degrades the run (compensation stays on the last good model).
template <control::ControlLaw Law>
void learn_in_order(BatchLearner<Law>& learner, const std::vector<typename Law::Sample>& batch, bool excluded,
                    std::uint64_t t, const ActivationSchedule& schedule, ResultOf<Law>& result,
                    std::deque<Snapshot<typename Law::Model>>& pending, const ObserversOf<Law>& observers,
                    ObserverFault& learning, ObserverFault& observing, Supervisor& sup) {
  bool accepted = false;
  const bool ok = learning.call([&] {
    accepted = !excluded && learner.learn(batch);
    if (!accepted) ++result.snapshots_rejected;
    pending.push_back({learner.model(), learner.version(), schedule.activation_tick(t)});
    ++result.snapshots_published;
  });
  if (!ok) {
    sup.learner_degraded_from_rt(t, 1.0);
    return;
  }
  if (observers.snapshots) {
    (void)observing.call([&] {
      observers.snapshots({learner.version(), schedule.activation_tick(t), accepted}, learner.model());
    });
  }
}

template <control::ControlLaw Law>
ResultOf<Law> run_single(PlantIo& plant, SetpointSource& setpoints, const Law& law, const typename Law::Model& initial,
                         const RuntimeConfig& c, const ObserversOf<Law>& observers, AxisControl* control) {
  const auto& sink = observers.records;
  using Model = typename Law::Model;
  ResultOf<Law> result(initial);
  const ActivationSchedule schedule(c.schedule, c.loop.ticks);
  auto events = std::make_unique<EventRing>();
  Supervisor sup(c.safety, c.loop, events.get(), control);
  const RunEnd end{c.loop.ticks, tail_limit(c)};
  FastTick<Law> fast(law, plant, setpoints, sup);
  BatchLearner<Law> learner(law, initial);
  Model active = initial;
  std::uint64_t active_version = 0;
  std::deque<Snapshot<Model>> pending;
  std::vector<typename Law::Sample> batch;
  batch.reserve(c.schedule.batch_ticks);
  bool excluded = false;    // the batch holds a tick the axis did not run
  ObserverFaults observed;  // the observers that threw
  ObserverFault learning;   // the learner threw: compensation stays on the last good model
  LoopStats tail_stats;     // the stop's ticks after the run's last: not the run's statistics
  CommandHash hash;
  for (std::uint64_t t = 0;; ++t) {
    RunEnd::before_from_rt(t, c.loop.ticks, sup);
    while (sup.running() && !pending.empty() && pending.front().activation_tick == t) {
      active = pending.front().model;
      active_version = pending.front().version;
      pending.pop_front();
      ++result.stats.snapshots_applied;
    }
    const std::int64_t start = now_ns();
    fast.read_from_rt(t, t < c.loop.ticks ? result.stats : tail_stats);
    TickRecord<typename Law::Sample> record;
    fast.write_from_rt(fast.feedforward_from_rt(active), active, active_version, record);
    if (t < c.loop.ticks) {
      result.stats.compute.record(now_ns() - start);
      hash.add(record.command.omega_ref_rad_s);
      result.stats.ticks = t + 1;
    }
    if (sink) (void)observed.records.call([&] { sink(record); });
    (void)drain_events(*events, result, observers, observed.events);
    if (end.after_from_rt(t, fast.plant_ended_from_rt(), sup)) break;
    if (t >= c.loop.ticks) continue;
    excluded = excluded || record.state != AxisState::kRunning;
    if (schedule.samples(t)) batch.push_back(record.sample);
    if (schedule.ends_batch(t)) {
      if (schedule.publishes(t) && !learning.failed) {
        learn_in_order(learner, batch, excluded, t, schedule, result, pending, observers, learning, observed.snapshots,
                       sup);
      }
      batch.clear();
      excluded = false;
    }
  }
  (void)drain_events(*events, result, observers, observed.events);
  finish_result(result, sup, c.loop.ticks, *events);
  result.telemetry_error = observed.error();
  result.learner_error = learning.error;
  result.command_hash = hash.value();
  result.final_model = learner.model();
  return result;
}

}  // namespace ehlc::rt::detail
