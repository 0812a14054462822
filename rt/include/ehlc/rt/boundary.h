// The runtime's boundary: where the fast thread gets its sensor frames and setpoints and where
// its commands go. The simulated actuator (io/rig/simulated_plant.h) is one plant behind it, the
// DDS plant of io/ another; a reference evaluated in the process is one setpoint source, a
// setpoint topic another. rt knows none of them.
//
// Every method is called from the fast thread once per tick and must be real-time safe:
// noexcept, no allocation, no lock, no blocking call.
#pragma once

#include <cstdint>

#include "ehlc/control/signals.h"
#include "ehlc/rt/clock.h"

namespace ehlc::rt {

class PlantIo {
 public:
  PlantIo() = default;
  PlantIo(const PlantIo&) = delete;
  PlantIo& operator=(const PlantIo&) = delete;
  virtual ~PlantIo() = default;
  /// kRealtime, before each tick: returns at `deadline_ns` (CLOCK_MONOTONIC), the tick's instant
  /// on the loop's schedule, and returns it: the instant the tick became due. A plant that can
  /// tell when the frame for `tick` has arrived may return as soon as it has, before the
  /// deadline, with the instant it arrived (the tick on arrival); the deadline stays the latest
  /// start, and a frame not there by then is a miss. The runtime records the tick's start minus
  /// that instant as its wake-up latency either way. `tick` is the tick's index on the schedule
  /// from LoopConfig::start_ns: the tick's number plus LoopStats::start_shift_periods (the
  /// periods tick 0 came after start_ns), so that it names the frame due at that instant.
  virtual std::int64_t wait_from_rt(std::uint64_t tick, std::int64_t deadline_ns) noexcept {
    (void)tick;
    sleep_until_ns(deadline_ns);
    return deadline_ns;
  }
  /// The sensor frame for `tick`. False when none is available; the runtime counts it and
  /// holds the previous valid frame.
  virtual bool read_from_rt(std::uint64_t tick, control::SensorFrame& out) noexcept = 0;
  /// The command computed at `tick`.
  virtual void write_from_rt(std::uint64_t tick, const control::Command& command) noexcept = 0;
  /// True once the plant is gone or the run was asked to stop: the runtime ends the run after
  /// the tick that found it (RunResult::ended_early), its last command already written.
  [[nodiscard]] virtual bool ended_from_rt() const noexcept { return false; }
};

class SetpointSource {
 public:
  SetpointSource() = default;
  SetpointSource(const SetpointSource&) = delete;
  SetpointSource& operator=(const SetpointSource&) = delete;
  virtual ~SetpointSource() = default;
  /// What the axis is asked to do at `tick`.
  virtual control::Setpoint setpoint_from_rt(std::uint64_t tick) noexcept = 0;
};

}  // namespace ehlc::rt
