// The control runtime (rt/) on its own against the simulated actuator (`ehlc control`): the P
// regulator and the compensator h*(y_ref, v, y) tracking a 50 mm, 0.1 Hz sine, and a report of
// what the loop did: tracking error, snapshots, deadline misses, latency histograms.
#pragma once

#include <iosfwd>
#include <string>

#include "ehlc/control/compensation.h"
#include "ehlc/io/base/stop.h"
#include "ehlc/io/files/checkpoint.h"
#include "ehlc/io/files/plant_config.h"
#include "ehlc/rt/config.h"
#include "ehlc/rt/realtime_setup.h"
#include "ehlc/rt/safety.h"

namespace ehlc::io {

struct LocalRunOptions {
  rt::RuntimeConfig runtime;
  control::CompensationConfig law;  ///< indirect compensation h*(y_ref, v, y) by default
  std::string model_path;           ///< initial compensator (.ehlc); empty: an empty 15^3 grid
  std::string csv_path;             ///< telemetry, one row per tick; empty: none
  /// --checkpoint, --checkpoint-every, --resume (checkpoint.h); --resume replaces model_path.
  CheckpointOptions checkpoint;
  bool realtime_setup = false;    ///< SCHED_FIFO + affinity + mlockall for the fast thread
  bool require_realtime = false;  ///< with realtime_setup: a refused setting throws rt::RealtimeRefused
  /// Where a stop request (a signal) comes from: the run stops in order. Not owned; may be null.
  StopFlag* stop = nullptr;
};

/// Runs options.runtime.loop.ticks ticks (the axis's safety from the plant, axis_safety.h),
/// prints the report to `out` and returns how the axis ended.
rt::StopReport run_local(const PlantConfig& plant, const LocalRunOptions& options, std::ostream& out);

}  // namespace ehlc::io
