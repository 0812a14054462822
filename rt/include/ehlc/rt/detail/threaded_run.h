// Internal to the runtime: kLockstep and kRealtime (runtime.h): two threads, three with a sink.
// The fast thread (fast_loop.h), the learner (learner_thread.h) and telemetry
// (telemetry_thread.h) share the channels of threaded_channels.h; this starts them, releases the
// fast thread once every thread's real-time setup is known, joins them and assembles the result.
#pragma once

#include <atomic>
#include <cerrno>
#include <chrono>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <utility>

#include "ehlc/control/law.h"
#include "ehlc/rt/activation.h"
#include "ehlc/rt/boundary.h"
#include "ehlc/rt/config.h"
#include "ehlc/rt/detail/fast_loop.h"
#include "ehlc/rt/detail/learner_thread.h"
#include "ehlc/rt/detail/run_common.h"
#include "ehlc/rt/detail/telemetry_thread.h"
#include "ehlc/rt/detail/threaded_channels.h"
#include "ehlc/rt/realtime_setup.h"
#include "ehlc/rt/safety.h"

namespace ehlc::rt::detail {

// ---- kLockstep and kRealtime: two threads (three with a sink) ----
template <control::ControlLaw Law>
class ThreadedRun {
 public:
  using Model = typename Law::Model;

  ThreadedRun(PlantIo& plant, SetpointSource& setpoints, const Law& law, const Model& initial, const RuntimeConfig& c,
              const ObserversOf<Law>& observers, AxisControl* control)
      : c_(c),
        observers_(observers),
        lockstep_(c.loop.mode == Mode::kLockstep),
        schedule_(c.schedule, c.loop.ticks),
        result_(initial),
        ch_(initial, c),
        learner_(law, initial, c, observers, schedule_, ch_, result_),
        telemetry_(c, observers, ch_, result_, observed_),
        fast_(plant, setpoints, law, c, observers, control, schedule_, ch_, result_) {}

  /// Throws std::runtime_error, before the first tick, when a thread cannot be started (the
  /// threads already started are stopped and joined first), or when ThreadPlacement::require
  /// is set and the fast thread's real-time setup was refused.
  ResultOf<Law> run() && {
    std::thread slow = start("learner", ThreadRole::kLearner, [this] { learner_.loop(); });
    std::thread telemetry = start("telemetry", ThreadRole::kTelemetry, [this] { telemetry_.loop(); });
    std::thread fast = start("fast", ThreadRole::kFast, [this] { fast_.loop(); });
    const int started =
        static_cast<int>(slow.joinable()) + static_cast<int>(telemetry.joinable()) + static_cast<int>(fast.joinable());
    release_after_setup(started);
    // Only the threads that started: join() on one that did not would throw past the others.
    for (std::thread* t : {&fast, &slow, &telemetry}) {
      if (t->joinable()) t->join();
    }
    ThreadStart& s = ch_.startup;
    if (s.refused) throw RealtimeRefused(s.error);
    if (!s.error.empty()) throw std::runtime_error(s.error);
    append(result_.realtime, learner_.report());
    append(result_.realtime, telemetry_.report());
    append(result_.realtime, fast_.report());
    result_.command_hash = fast_.command_hash();
    result_.learner_ring_overflows = ch_.learner_ring->overflows();
    result_.telemetry_ring_overflows = ch_.telemetry_ring->overflows();
    result_.stats_dropped = ch_.stats_ring->overflows();
    result_.learner_wakeups = ch_.learner_bell.wakeups();
    result_.telemetry_wakeups = ch_.telemetry_bell.wakeups();
    result_.learner_error = learner_.learning().error;
    observed_.snapshots = learner_.snapshot_fault();  // the learner's, joined
    result_.telemetry_error = observed_.error();
    return std::move(result_);
  }

 private:
  static void append(RealtimeReport& to, const RealtimeReport& from) {
    to.applied.insert(to.applied.end(), from.applied.begin(), from.applied.end());
    to.not_applied.insert(to.not_applied.end(), from.not_applied.begin(), from.not_applied.end());
  }

  // Real time: each thread applies its own settings as it starts and says so (ready); the fast
  // thread then waits for the go before tick 0. Meanwhile, on this thread, what took effect is
  // handed to RunObservers::realtime (printed, published) before any command, and with
  // ThreadPlacement::require a refused setting of any thread ends the run with none written.
  void release_after_setup(int started) {
    ThreadStart& s = ch_.startup;
    if (!lockstep_) {
      // acquire: pairs with each thread's release increment, after its report (or the fast
      // thread's setup error) was written; every thread started says so once, first thing.
      while (s.ready.load(std::memory_order_acquire) < started) {
        std::this_thread::sleep_for(std::chrono::microseconds(100));
      }
      RealtimeReport all;
      append(all, learner_.report());
      append(all, telemetry_.report());
      append(all, fast_.report());
      if (c_.threads.require && !all.not_applied.empty() && s.error.empty()) {
        std::string what = "real-time setup required, refused:";
        for (const std::string& n : all.not_applied) what += " " + n + ";";
        s.error = what;
        s.refused = true;  // read after the join
        s.abort = true;
      } else if (observers_.realtime && s.error.empty()) {
        (void)observed_.realtime.call([&] { observers_.realtime(all); });
      }
    }
    s.go.store(true, std::memory_order_release);  // release: abort and error before it
  }

  // A thread of the run, or none (and the run ends before its first tick) if it cannot start.
  template <typename F>
  std::thread start(const char* name, ThreadRole role, F&& body) {
    if (!ch_.startup.error.empty()) return {};
    try {
      if (c_.test.fail_thread == role) throw std::system_error(EAGAIN, std::generic_category(), "injected by a test");
      const std::string full = std::string("ehlc-") + name;  // ehlc-fast, ehlc-learner, ehlc-telemetry
      std::thread t(std::forward<F>(body));
      (void)name_thread(t, full.c_str());
      return t;
    } catch (const std::system_error& e) {
      ch_.startup.error = std::string("could not start the ") + name + " thread: " + e.what();
    }
    ch_.end_fast_from_rt();  // the threads already started then end
    return {};
  }

  const RuntimeConfig& c_;
  const ObserversOf<Law>& observers_;
  const bool lockstep_;
  const ActivationSchedule schedule_;
  ResultOf<Law> result_;  // each thread writes its own fields; all of it read after the join
  ThreadedChannels<Law> ch_;
  ObserverFaults observed_;  // records, stats, events: the telemetry thread's; realtime: this thread's
  LearnerThread<Law> learner_;
  TelemetryThread<Law> telemetry_;
  FastLoop<Law> fast_;
};

}  // namespace ehlc::rt::detail
