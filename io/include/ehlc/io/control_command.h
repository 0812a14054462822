// `ehlc control`: runs the control runtime (rt/) against the simulated actuator and reports
// what the loop did: tracking error, snapshots, deadline misses, latency histograms.
#pragma once

#include <iosfwd>
#include <string>

#include "ehlc/control/compensation.h"
#include "ehlc/io/plant_config.h"
#include "ehlc/rt/config.h"

namespace ehlc::io {

struct ControlOptions {
  rt::RuntimeConfig runtime;
  control::CompensationConfig law;  ///< indirect compensation h*(y_ref, v, y) by default
  std::string model_path;  ///< initial compensator (.ehlc); empty: an empty 15^3 grid
  std::string csv_path;    ///< telemetry, one row per tick; empty: none
  bool realtime_setup = false;  ///< SCHED_FIFO + affinity + mlockall for the fast thread
};

void run_control_command(const PlantConfig& plant, const ControlOptions& options, std::ostream& out);

}  // namespace ehlc::io
