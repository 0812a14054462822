// Internal to the runtime: the telemetry thread of kLockstep and kRealtime (threaded_run.h): the
// fast thread's events, interval statistics and records (threaded_channels.h), to the observers.
#pragma once

#include <atomic>
#include <chrono>
#include <optional>
#include <thread>

#include "ehlc/control/law.h"
#include "ehlc/rt/config.h"
#include "ehlc/rt/detail/run_common.h"
#include "ehlc/rt/detail/threaded_channels.h"
#include "ehlc/rt/realtime_setup.h"
#include "ehlc/rt/result.h"

namespace ehlc::rt::detail {

template <control::ControlLaw Law>
class TelemetryThread {
 public:
  using Record = TickRecord<typename Law::Sample>;

  /// `observed`: the faults of the records, stats and events observers, this thread's to write.
  TelemetryThread(const RuntimeConfig& c, const ObserversOf<Law>& observers, ThreadedChannels<Law>& ch,
                  ResultOf<Law>& result, ObserverFaults& observed)
      : c_(c),
        sink_(observers.records),
        observers_(observers),
        ch_(ch),
        result_(result),
        observed_(observed),
        lockstep_(c.loop.mode == Mode::kLockstep) {}

  // The telemetry thread: the fast thread's events, interval statistics and records, to the
  // observers. An observer that throws is not called again (its error in the result).
  void loop() {
    if (!lockstep_) report_ = apply_realtime_to_this_thread(c_.threads.slow, "telemetry thread");
    ch_.startup.ready.fetch_add(1, std::memory_order_release);  // release: the report before it
    for (;;) {
      const bool done = ch_.fast_done.load(std::memory_order_acquire);  // before the pop, as the learner's
      if (drain_events(*ch_.events, result_, observers_, observed_.events)) continue;
      if (const std::optional<IntervalStats> s = ch_.stats_ring->try_pop()) {
        if (observers_.stats) (void)observed_.stats.call([&] { observers_.stats(*s); });
        continue;
      }
      const std::optional<Record> r = sink_ ? ch_.telemetry_ring->try_pop() : std::nullopt;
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
        (void)ch_.telemetry_bell.wait(ch_.bell_timeout_ns);
      }
    }
    (void)drain_events(*ch_.events, result_, observers_, observed_.events);
  }

  /// This thread's real-time setup (read once it said it is ready, or after the join).
  [[nodiscard]] const RealtimeReport& report() const noexcept { return report_; }

 private:
  const RuntimeConfig& c_;
  const RecordSink<typename Law::Sample>& sink_;
  const ObserversOf<Law>& observers_;
  ThreadedChannels<Law>& ch_;
  ResultOf<Law>& result_;     // this thread's fields: the events
  ObserverFaults& observed_;  // this thread's: records, stats, events
  const bool lockstep_;
  RealtimeReport report_;
};

}  // namespace ehlc::rt::detail
