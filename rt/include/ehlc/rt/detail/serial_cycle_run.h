// Internal to the runtime: kSerialCycle, the serial cycle after the paper's §II-C (runtime.h,
// config.h's SerialCycle): one thread, learning and inference once per cycle of B ticks.
#pragma once

#include <cstdint>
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

// ---- kSerialCycle: the serial cycle (config.h, SerialCycle) ----
// Cycle k spans ticks [kB, (k+1)B). Its first tick acquires the frame F_k; the computation on
// F_k, in the paper's order (learn from F_k's sample, infer the compensation from F_k,
// extrapolate it, add the regulator), takes the cycle and its command acts from the next
// cycle's first tick. Until the first computation ends the command is zero, or the regulator
// alone when it runs every tick.
template <control::ControlLaw Law>
class SerialCycleRun {
 public:
  using Sample = typename Law::Sample;

  SerialCycleRun(PlantIo& plant, SetpointSource& setpoints, const Law& law, const typename Law::Model& initial,
                 const RuntimeConfig& c, AxisControl* control)
      : law_(law),
        c_(c),
        schedule_(c.schedule, c.loop.ticks),
        events_(std::make_unique<EventRing>()),
        sup_(c.safety, c.loop, events_.get(), control),
        fast_(law, plant, setpoints, sup_),
        learner_(law, initial) {
    batch_.reserve(c.schedule.batch_ticks);
  }

  ResultOf<Law> run(const ObserversOf<Law>& observers) && {
    const auto& sink = observers.records;
    ResultOf<Law> result(learner_.model());
    const RunEnd end{c_.loop.ticks, tail_limit(c_)};
    CommandHash hash;
    for (std::uint64_t t = 0;; ++t) {
      RunEnd::before_from_rt(t, c_.loop.ticks, sup_);
      const std::int64_t start = now_ns();
      fast_.read_from_rt(t, t < c_.loop.ticks ? result.stats : tail_stats_);
      const bool cycle = t < c_.loop.ticks && sup_.running() && schedule_.starts_batch(t);
      if (cycle) end_cycle(t, result, observers);
      TickRecord<Sample> record;
      if (c_.serial.regulator_every_tick) {
        fast_.write_from_rt(applied_, learner_.model(), learner_.version(), record);
      } else {
        fast_.write_held_from_rt(held_, learner_.model(), learner_.version(), record);
      }
      if (cycle) {
        cycle_start_ = fast_.input();  // the acquisition the next computation works on
        have_cycle_start_ = true;
      }
      if (t < c_.loop.ticks) {
        result.stats.compute.record(now_ns() - start);
        hash.add(record.command.omega_ref_rad_s);
        result.stats.ticks = t + 1;
      }
      if (sink) (void)observed_.records.call([&] { sink(record); });
      (void)drain_events(*events_, result, observers, observed_.events);
      if (end.after_from_rt(t, fast_.plant_ended_from_rt(), sup_)) break;
      if (t < c_.loop.ticks && record.state == AxisState::kRunning && schedule_.samples(t)) {
        batch_.push_back(record.sample);
      }
    }
    (void)drain_events(*events_, result, observers, observed_.events);
    finish_result(result, sup_, c_.loop.ticks, *events_);
    result.telemetry_error = observed_.error();
    result.learner_error = learning_.error;
    result.command_hash = hash.value();
    result.final_model = learner_.model();
    return result;
  }

 private:
  // At tick t, the first of a cycle: the computation begun one cycle ago on cycle_start_ ends.
  void end_cycle(std::uint64_t t, ResultOf<Law>& result, const ObserversOf<Law>& observers) {
    if (!batch_.empty() && schedule_.learns(t - 1) && !learning_.failed) {
      bool accepted = false;
      const bool ok = learning_.call([&] {
        accepted = learner_.learn(batch_);
        if (!accepted) ++result.snapshots_rejected;
        ++result.snapshots_published;
        ++result.stats.snapshots_applied;
      });
      if (!ok) {
        sup_.learner_degraded_from_rt(t, 1.0);
      } else if (observers.snapshots) {
        (void)observed_.snapshots.call([&] {
          observers.snapshots({learner_.version(), t, accepted}, learner_.model());
        });
      }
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
    if (!c_.serial.regulator_every_tick) law_.command_from_rt(past, applied_, held_);
  }

  const Law& law_;
  const RuntimeConfig& c_;
  const ActivationSchedule schedule_;
  std::unique_ptr<EventRing> events_;
  Supervisor sup_;
  FastTick<Law> fast_;
  BatchLearner<Law> learner_;
  ObserverFault learning_;
  ObserverFaults observed_;
  LoopStats tail_stats_;  // the stop's ticks after the run's last: not the run's statistics
  std::vector<Sample> batch_;
  control::Feedforward applied_;      // the extrapolated feedforward of the current cycle
  control::LawStep<Sample> held_{};   // the cycle's whole step (regulator once per cycle)
  control::TickInput cycle_start_{};  // the acquisition the running computation works on
  bool have_cycle_start_ = false;
  bool had_feedforward_ = false;
  double c_cur_ = 0.0;
};

}  // namespace ehlc::rt::detail
