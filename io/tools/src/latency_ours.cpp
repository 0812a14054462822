// The latency benchmark's blocks of ours in this process (latency_ours.h).
#include "latency_ours.h"

#include <algorithm>
#include <limits>

#include "ehlc/io/base/stop.h"
#include "ehlc/io/files/axis_safety.h"
#include "ehlc/io/files/names.h"
#include "ehlc/io/rig/compensation_runtime.h"
#include "latency_setup.h"

namespace ehlc::io::latency_bench {
namespace {

constexpr double kLearnEverySeconds = 0.2;  // a learning batch, and its activation lag (1 kHz's 200 ticks)

// As `ehlc control --rt` runs, at `rate_hz` for `ticks` ticks: the learner learning a batch
// every 0.2 s whatever the rate (200 ticks at 1 kHz, 2000 at 10 kHz), its snapshot active 0.2 s
// later, each capped to fit the rings (config.h); a refused real-time setting is an error. One
// safety setting differs from `ehlc control`'s: overruns in a row never trip the axis (a
// scenario's overruns_trip may be raised as well): a trip would end the block early, its later
// misses uncounted and fewer wake-ups ours than cyclictest's. Each overrun is a miss instead.
rt::RuntimeConfig our_runtime(std::int64_t rate_hz, std::uint64_t ticks, const plant::ActuatorParams& params) {
  rt::RuntimeConfig c;
  c.loop.mode = rt::Mode::kRealtime;
  c.loop.period_ns = period_ns_of(rate_hz);
  c.loop.ticks = ticks;
  const std::uint64_t learn_ticks =
      std::clamp<std::uint64_t>(ticks_of(rate_hz, kLearnEverySeconds), 1, rt::kRingCapacity / 4);
  c.schedule.batch_ticks = static_cast<std::uint32_t>(learn_ticks);
  c.schedule.activation_lag_ticks = static_cast<std::uint32_t>(learn_ticks);
  c.safety = safety_for(params);
  c.safety.overruns_trip = std::numeric_limits<std::uint32_t>::max();
  c.threads = rt::ThreadPlacement::two_core();
  c.threads.require = true;
  return c;
}

}  // namespace

OurSetup::OurSetup(std::int64_t rate_hz, std::uint64_t ticks) : runtime(our_runtime(rate_hz, ticks, rig.params)) {
  law.check(initial);
}

Block our_block(const CompensationResult& r, std::uint64_t ticks, const TrackingError& tracking) {
  Block b;
  b.program = Program::kOurs;
  b.ticks = ticks;
  b.wake.add(r.stats.wake_latency);
  b.compute.add(r.stats.compute);
  b.wakeups = r.stats.wake_latency.count();
  b.misses = r.stats.overruns;
  b.skipped_ticks = r.stats.skipped_ticks;
  b.snapshots_applied = r.stats.snapshots_applied;
  b.late_snapshots = r.stats.late_snapshots;
  b.ring_overflows = r.learner_ring_overflows + r.telemetry_ring_overflows;
  b.records = tracking.records();
  b.tracking_rms_m = tracking.rms_m();
  b.stop = rt::stop_cause_name(r.stop.cause);
  b.sensor_misses = r.stats.sensor_misses;
  b.start_shift_periods = r.stats.start_shift_periods;
  return b;
}

std::optional<Block> run_our_block(std::int64_t rate_hz, std::uint64_t ticks, StopFlag* stop,
                                   std::vector<std::string>& applied) {
  const OurSetup s(rate_hz, ticks);
  LocalRig rig(s.rig, s.reference, s.runtime.loop.period_ns);
  TrackingError tracking;
  rt::RunObservers<control::CompensationSample, fuzzy::RuleBase> observers;
  observers.records = [&tracking](const CompensationRecord& rec) { tracking.add_from_telemetry(rec); };
  rt::AxisControl axis;
  const AttachedAxis attached(stop, axis);
  const CompensationResult r = rt::run(rig.plant, rig.setpoints, s.law, s.initial, s.runtime, observers, &axis);
  if (stop != nullptr && stop->requested()) return std::nullopt;
  if (applied.empty()) applied = r.realtime.applied;
  return our_block(r, ticks, tracking);
}

}  // namespace ehlc::io::latency_bench
