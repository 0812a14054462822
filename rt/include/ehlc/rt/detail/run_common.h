// Internal to the runtime: the pieces every mode of run() shares (modes.h dispatches to them):
// the snapshot the learner publishes, the run's end, the observers' faults, the fast thread's
// usage probe, and the slow side's drain of the axis's events.
#pragma once

#include <cstdint>
#include <exception>
#include <optional>
#include <string>

#include "ehlc/control/law.h"
#include "ehlc/rt/clock.h"
#include "ehlc/rt/config.h"
#include "ehlc/rt/detail/supervisor.h"
#include "ehlc/rt/result.h"
#include "ehlc/rt/safety.h"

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

/// The stop's tail after the run's last tick is bounded: the longest stop, hold and valve,
/// with margin (Supervisor's stages are each bounded; this is the loop's own bound).
inline std::uint64_t tail_limit(const RuntimeConfig& c) noexcept {
  const SafetyConfig& s = c.safety;
  const double seconds = Supervisor::max_stop_s(s) + s.hold_s + s.brake_engage_s + s.enable_s;
  return static_cast<std::uint64_t>(seconds * 1e9 / static_cast<double>(c.loop.period_ns)) + 16;
}

/// Each tick's bookkeeping of the run's end, the same in every mode: the stop at the run's last
/// tick (done), a plant that ended, and whether the loop is over.
struct RunEnd {
  std::uint64_t ticks;
  std::uint64_t limit;

  // [rt-begin] the fast thread, every tick
  /// Before tick t: past the run's last tick the stop begins (done) and tail ticks are counted.
  static void before_from_rt(std::uint64_t t, std::uint64_t ticks, Supervisor& sup) noexcept {
    if (t < ticks) return;
    sup.stop_from_rt(t, StopCause::kDone);
    sup.count_tail_tick();
  }
  /// After tick t: whether the loop ends (the stop wrote its last command, or the tail's bound).
  /// The bound counts the tail's ticks run, not tick numbers: a stall that skips past it must
  /// not end the loop before the stop.
  [[nodiscard]] bool after_from_rt(std::uint64_t t, bool plant_ended, Supervisor& sup) const noexcept {
    if (plant_ended) sup.stop_from_rt(t, StopCause::kPlantGone);
    return sup.finished() || sup.report().tail_ticks >= limit;
  }
  // [rt-end]
};

/// What an exception says, never throwing itself.
inline void keep_message(std::string& to, const char* what) noexcept {
  try {
    to = what != nullptr && *what != '\0' ? what : "an exception without a message";
  } catch (...) {
    to.clear();  // no memory for the message: the flag that goes with it still says it failed
  }
}

/// A sink or observer on the slow side that threw: not called again, its error kept.
struct ObserverFault {
  bool failed = false;
  std::string error;

  /// Calls f(); false if it threw (then and ever after).
  template <typename F>
  bool call(F&& f) noexcept {
    if (failed) return false;
    try {
      f();
      return true;
    } catch (const std::exception& e) {
      keep_message(error, e.what());
    } catch (...) {
      keep_message(error, "an exception that is not a std::exception");
    }
    failed = true;
    return false;
  }
};

/// The observers (RunObservers), each on its own: one that throws is not called again, and
/// the others go on (telemetry without the statistics, say).
struct ObserverFaults {
  ObserverFault records, stats, events, snapshots, realtime;

  /// "records: what it threw; ..." for those that threw; empty if none did.
  [[nodiscard]] std::string error() const {
    std::string all;
    const auto add = [&all](const char* name, const ObserverFault& f) {
      if (f.failed) all += (all.empty() ? "" : "; ") + std::string(name) + ": " + f.error;
    };
    add("records", records);
    add("stats", stats);
    add("events", events);
    add("snapshots", snapshots);
    add("realtime", realtime);
    return all;
  }
};

/// A test's probe of the fast thread's own usage (TestHooks::fast_usage): getrusage when tick
/// `warmup_ticks` begins and after the run's last tick, the ticks and the sleeps in between.
class UsageProbe {
 public:
  explicit UsageProbe(ThreadUsage* usage) noexcept : usage_(usage) {}
  // [rt-begin] the fast thread, every tick (nothing but a null test without the hook)
  void before_sleep_from_rt(std::uint64_t t, std::uint64_t ticks, std::int64_t deadline) noexcept {
    if (usage_ == nullptr || t < usage_->warmup_ticks || t >= ticks) return;
    if (!started_) {  // the first tick from warmup_ticks on (it may have been skipped)
      started_ = read(usage_->at_warmup);
      if (!started_) return;
    }
    ++usage_->ticks;
    if (deadline > now_ns()) ++usage_->sleeps;
  }
  void after_tick_from_rt(std::uint64_t t, std::uint64_t ticks) noexcept {
    if (usage_ != nullptr && started_ && t + 1 >= ticks && !usage_->measured) usage_->measured = read(usage_->at_end);
  }
  // [rt-end]

 private:
  static bool read(ThreadUsage::Counts& c) noexcept {
    return thread_usage(c.minor_faults, c.major_faults, c.voluntary_switches, c.involuntary_switches);
  }
  ThreadUsage* usage_;
  bool started_ = false;
};

/// Drains the fast thread's events to the observer and the result (on the slow side).
/// Whether there was any.
template <typename Result, typename Observers>
bool drain_events(EventRing& ring, Result& result, const Observers& observers, ObserverFault& fault) {
  bool any = false;
  while (const std::optional<AxisEvent> e = ring.try_pop()) {
    any = true;
    const bool overrun = e->kind == AxisEvent::Kind::kTicksSkipped;
    if (!overrun || ++result.overrun_events <= kOverrunEventsKept) result.events.push_back(*e);
    if (observers.events) (void)fault.call([&] { observers.events(*e); });
  }
  return any;
}

template <typename Result>
void finish_result(Result& result, const Supervisor& sup, std::uint64_t loop_ticks, const EventRing& ring) {
  result.stop = sup.final_report();
  result.ended_early = result.stop.stop_tick < loop_ticks;
  result.events_dropped = ring.overflows();
}

}  // namespace ehlc::rt::detail
