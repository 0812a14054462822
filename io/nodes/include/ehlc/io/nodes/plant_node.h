// `ehlc plant-node`: the simulated actuator as its own DDS participant, the plant side of the
// contract in docs/dds.md. It publishes the actuator state and applies the commands of one
// axis, one run after another, as the controller's run descriptions ask:
//
//   stepped   after state k it waits for the command answering k, advances the simulator
//             exactly one period with it, measures once and publishes state k+1: a run over
//             DDS is the in-process lockstep run, bit for bit.
//   realtime  its own clock: every period it integrates the elapsed period (the command
//             switching at the instant it arrived, so the transport's delay is in the physics),
//             measures and publishes. Its command watchdog: no command for N periods -> the
//             hold action (zero pump speed, the load-holding valve closed) and an event.
//
// Either way the drive keeps limits of its own (drive_limits.h): a window, a speed, a braking
// distance, and commands that are finite and in range; each holds the drive as the watchdog does.
// It takes commands only from the participant it compared descriptions with, in sequence.
//
// Before tick 0 it compares the controller's description with its own, computed from its own
// scenario file (or plant file, period and initial position), and refuses a mismatch.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <filesystem>
#include <iosfwd>
#include <string>

#include "ehlc/io/base/stop.h"
#include "ehlc/io/dds/io_pump.h"
#include "ehlc/rt/realtime_setup.h"

namespace ehlc::io {

struct PlantNodeOptions {
  dds_domainid_t domain = 0;
  std::uint16_t axis = 1;
  LinkTiming timing = LinkTiming::kStepped;
  /// The scenario whose runs it serves; empty: the plant of `params` for any run.
  std::filesystem::path scenario;
  bool embedded_scenario = false;     ///< the embedded default scenario
  double time_scale = 1.0;            ///< as the controller's `ehlc run --time-scale`
  std::string params;                 ///< without a scenario: the plant file (empty: the embedded lab rig)
  double period_us = 1000.0;          ///< without a scenario
  double initial_position_m = 0.125;  ///< without a scenario
  std::uint32_t watchdog_periods = 50;
  double max_seconds = 0.0;  ///< wall-clock limit; 0: none
  double peer_timeout_s = 20.0;
  std::filesystem::path latency_out;  ///< round-trip histogram (JSON) of the runs served; empty: none
  /// The drive's own limits (drive_limits.h), a [drive] table; empty: the plant's defaults.
  std::filesystem::path drive;
  /// A service's plant (`ehlc serve`'s segments): runs without end, any number of them, each as
  /// long as its controller describes it, against one actuator for the node's life, so that
  /// each goes on from where the last left the piston (its clock too).
  bool service = false;
  /// `--rt`: the node's loop (the simulator, the states out, the commands in, its watchdog) at
  /// `loop`'s SCHED_FIFO priority, and Cyclone's receive threads, through which every command
  /// comes, at `receive_priority`, above it: the receive thread that signals the loop's waitset
  /// holds the reader's locks until it has delivered the command (docs/deploy.md, the priority
  /// plan). The process-wide setup (mlockall, the heap reserve) is the command's, as the
  /// controller's. What took effect is printed, and published as events.
  bool realtime = false;
  /// `--require-rt`: a refused setting is an error before the first run (RealtimeRefused).
  bool require_realtime = false;
  /// A clock of its own, as another machine's would be: faster than CLOCK_MONOTONIC by this many
  /// parts per million, and this many seconds ahead of it (`--clock-ppm`, `--clock-offset-s`).
  /// Its periods, its timestamps and its checks of time are on it; the controller follows its
  /// states' arrivals, and no figure compares the two clocks (docs/dds.md, "Two clocks").
  double clock_ppm = 0.0;
  double clock_offset_s = 0.0;
  rt::ThreadRealtimeConfig loop{.enabled = true, .fifo = true, .priority = 62, .cpu = -1, .lock_memory = false};
  int receive_priority = 65;
};

/// Serves runs until the controller's last one (its description's run_count; in service mode,
/// never), the time limit or a signal. Returns the exit status: 0 when every run was served; throws for a refused
/// description or a controller that stopped answering.
int run_plant_node(const PlantNodeOptions& options, StopFlag& stop, std::ostream& out);

}  // namespace ehlc::io
