// The control runtime, generic over a control law (control/law.h) and a plant boundary
// (boundary.h): a fast thread that runs one tick per period (read the frame and the setpoint,
// infer the feedforward from the active model snapshot, let the law add its feedback, write the
// command, hand the tick's record on), and a slow thread that learns from the records in
// batches and publishes model snapshots through a lock-free queue of snapshots (snapshot_buffer.h).
//
// Logical time makes it deterministic (activation.h): batch j's snapshot becomes active
// exactly at tick (j+1)B - 1 + L.
//
//   kSingleThread  the reference: the same tick and learning code, in one thread, in order.
//   kLockstep      two threads; at an activation tick the fast thread waits for its snapshot,
//                  so every run is bit-identical to kSingleThread, whatever the timing.
//   kRealtime      two threads, periodic wake-ups on CLOCK_MONOTONIC; the fast thread never
//                  waits: a snapshot that arrives after its activation tick is applied at the
//                  first tick after it arrives and counted as late (a deadline miss); one due
//                  within the run that never arrives is counted late too. A tick that overruns
//                  skips to the next deadline ahead; the skipped ticks are counted, never run. The
//                  learner's final model depends on timing here; compare commands.
// Snapshots whose activation tick lies beyond the run are not learnt or published.
//   kSerialCycle        a serial loop after the paper's §II-C: one thread; once per cycle of B ticks
//                  it learns the last cycle and computes the feedforward from the frame and
//                  setpoint read a cycle earlier, extrapolated linearly, c_n + (c_n - c_{n-1});
//                  the law's feedback still runs every tick. Compensation starts at the first
//                  cycle boundary at or after the law starts compensating.
//
// Thread rules: run() is called from one thread and returns when every thread it started has
// ended. The plant and the setpoint source are called from the fast thread only (the caller's
// thread in kSingleThread and kSerialCycle); the law from
// the fast thread (the _from_rt methods) and the learner (learn), read-only; the sink from the
// telemetry thread (or, single-threaded, from the caller's).
#pragma once

#include "ehlc/control/law.h"
#include "ehlc/rt/boundary.h"
#include "ehlc/rt/config.h"
#include "ehlc/rt/result.h"
#include "ehlc/rt/safety.h"

namespace ehlc::rt {

/// Runs config.loop.ticks ticks of `law` against `plant`, tracking `setpoints`, the law's model
/// starting from `initial`. Throws std::invalid_argument for an invalid configuration or a
/// model that does not fit the law, before any thread starts.
template <control::ControlLaw Law>
RunResult<typename Law::Model> run(PlantIo& plant, SetpointSource& setpoints, const Law& law,
                                   const typename Law::Model& initial, const RuntimeConfig& config,
                                   const RecordSink<typename Law::Sample>& sink = {});

/// As above, with every observer of the run: the records, each snapshot as it is published
/// (on the learner thread), the live loop statistics and the axis's events (on the telemetry
/// thread); and, when `control` is given, requests from other threads (a stop) and the axis's
/// state for them to read (safety.h).
template <control::ControlLaw Law>
RunResult<typename Law::Model> run(PlantIo& plant, SetpointSource& setpoints, const Law& law,
                                   const typename Law::Model& initial, const RuntimeConfig& config,
                                   const RunObservers<typename Law::Sample, typename Law::Model>& observers,
                                   AxisControl* control = nullptr);

}  // namespace ehlc::rt

#include "ehlc/rt/detail/modes.h"
