// The axis's safety for a plant io knows (rt/safety.h has the state machine and the watchdogs):
// the settings that come from the actuator (stroke, speeds), and how a stop and its events are
// told on the terminal, in events and in the exit code.
#pragma once

#include <string>

#include "ehlc/plant/actuator.h"
#include "ehlc/rt/safety.h"

namespace ehlc::io {

/// rt's safety defaults with the actuator's limits: soft position limits 2 % of the stroke in
/// from each end, sensor ranges a little beyond the stroke and the speeds the rig can reach, the
/// command limited to the motor's top speed. (The valve's engage time stays rt's brake_engage_s,
/// 0.05 s, longer than the simulated valve's 0.03 s.)
rt::SafetyConfig safety_for(const plant::ActuatorParams& p);

/// One line: "tick 1234 (1.234 s): running -> stopping (stop requested)", "... trip: sensor
/// stale (50 ticks)", ...
std::string describe(const rt::AxisEvent& e, double period_s);

/// How the axis ended: "stopped (done) at tick N: hold at tick .., valve at tick .., disabled".
std::string describe(const rt::StopReport& r, double period_s);

/// The exit code for a run that ended so (main.cpp lists them): 0 done, 3 stopped on request
/// (a signal, an operator), 4 a trip (the axis faulted).
int exit_code(const rt::StopReport& r) noexcept;

inline constexpr int kExitStopped = 3;
inline constexpr int kExitTripped = 4;

}  // namespace ehlc::io
