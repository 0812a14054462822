// The axis's safety, sequenced by the runtime on the fast thread and defined by the control law
// (law.h: frame_valid_from_rt, hold_from_rt): the axis state machine, the three-stage safe stop,
// the watchdogs that trip it, and what a run reports of them. docs/runtime.md has the diagram.
//
//   disabled --enable--> enabling --released--> running --stop--> stopping --standstill--> holding
//                                                  |                  |                       |
//                                                  +--- a trip -------+-- a trip -------------+-- hold time -->
//   braking --valve engaged--> disabled (a stop) or faulted (a trip); nothing leaves faulted but
//   a reset, and no run starts from it (the caller's: rt::run begins disabled and enables once).
//
// The safe stop, in three stages:
//   stopping  a controlled stop: the reference ramps from the piston's position and speed to
//             standstill at SafetyConfig::stop_deceleration_m_s2; the law tracks it (no learning)
//   holding   a closed-loop standstill hold: law.hold_from_rt on the ramp's end (mode kHold),
//             for hold_s, while the sensors are valid
//   braking   the load-holding valve (or brake): mode kBrake, the hold speed kept for the
//             valve's engage time, then zero
// A sensor loss, a non-finite command or a plant that is gone go straight to braking, at zero
// speed (there is nothing valid to hold with). Every end of a run goes through it: the run's
// last tick (done), a stop request (a signal, an operator), a trip, a plant that ended.
#pragma once

#include <atomic>
#include <cstdint>

#include "ehlc/rt/cache_line.h"

namespace ehlc::rt {

enum class AxisState : std::uint8_t { kDisabled, kEnabling, kRunning, kStopping, kHolding, kBraking, kFaulted };
/// "disabled", "enabling", "running", "stopping", "holding", "braking", "faulted".
const char* axis_state_name(AxisState s) noexcept;

/// Why the axis stopped.
enum class StopCause : std::uint8_t {
  kNone,
  kDone,             ///< the run's last tick
  kRequested,        ///< a stop request (AxisControl: a signal, an operator)
  kPlantGone,        ///< the plant boundary ended the run (PlantIo::ended_from_rt)
  kSensorInvalid,    ///< SafetyConfig::invalid_frames_trip refused frames in a row
  kSensorStale,      ///< no new frame for SafetyConfig::sensor_timeout_s (kRealtime)
  kCommandInvalid,   ///< the law computed a command that is not finite (never written)
  kOverruns,         ///< SafetyConfig::overruns_trip consecutive deadline overruns (kRealtime)
  kSoftLimit,        ///< the stop from the current speed would pass a soft position limit
  kSetpointInvalid,  ///< SafetyConfig::invalid_setpoints_trip refused setpoints in a row
  kTimeout,          ///< lockstep waited longer than SafetyConfig::lockstep_timeout_s for the learner
  kDriveHeld,        ///< the plant's frame says its drive holds the load by itself (control::kDriveHeld)
};
/// "done", "stop requested", "plant gone", "sensor invalid", ...
const char* stop_cause_name(StopCause c) noexcept;
/// Whether the stop is a fault (the axis ends faulted): every cause but kDone and kRequested.
[[nodiscard]] constexpr bool is_fault(StopCause c) noexcept {
  return c != StopCause::kNone && c != StopCause::kDone && c != StopCause::kRequested;
}
/// Whether the cause goes straight to the valve rather than through the controlled stop.
[[nodiscard]] constexpr bool goes_to_valve(StopCause c) noexcept {
  return c == StopCause::kPlantGone || c == StopCause::kSensorInvalid || c == StopCause::kSensorStale ||
         c == StopCause::kCommandInvalid || c == StopCause::kDriveHeld;
}

struct SafetyConfig {
  // The safe stop.
  double stop_deceleration_m_s2 = 0.5;  ///< the controlled stop's ramp
  double hold_s = 0.2;                  ///< the closed-loop hold before the valve
  double brake_engage_s = 0.05;         ///< the valve's engage time: the hold speed is kept over it
  double enable_s = 0.0;                ///< the valve's release time, holding where the piston is; 0: at once
  // Soft position limits, with soft_limits: the stop from the current speed, at
  // stop_deceleration_m_s2, must end within them, and setpoints are limited to them. rt knows no
  // plant: io sets them from the actuator's stroke (io/files/axis_safety.h).
  bool soft_limits = false;
  double position_min_m = -1.0e9;
  double position_max_m = 1.0e9;
  // Sensor frames: beyond these (or not finite: the law's frame_valid_from_rt) a frame is
  // refused and the last valid one held. Defaults: only not finite; io sets the plant's.
  double sensor_position_min_m = -1.0e9;
  double sensor_position_max_m = 1.0e9;
  double sensor_speed_max_m_s = 1.0e9;
  double sensor_motor_speed_max_rad_s = 1.0e9;
  std::uint32_t invalid_frames_trip = 5;  ///< refused frames in a row that trip
  double sensor_timeout_s = 0.05;         ///< kRealtime: no new frame for this long trips
  // Commands: a finite command beyond this is limited to it; a non-finite one trips.
  double command_limit_rad_s = 1.0e9;
  // kRealtime: consecutive ticks that end after the next deadline, that trip.
  std::uint32_t overruns_trip = 5;
  // Setpoints, as they arrive: a non-finite one is refused (the last valid one held), one
  // beyond the soft limits (with soft_limits) limited to them; with limit_setpoints, the position is rate- and
  // acceleration-limited and the acceleration's change jerk-limited.
  bool limit_setpoints = false;
  double setpoint_speed_max_m_s = 0.2;
  double setpoint_accel_max_m_s2 = 2.0;
  double setpoint_jerk_max_m_s3 = 100.0;
  std::uint32_t invalid_setpoints_trip = 10;  ///< refused setpoints in a row that trip
  // The learner (not an axis fault: compensation freezes on the last good snapshot).
  double learner_stall_s = 2.0;      ///< kRealtime: a snapshot this late freezes compensation
  double lockstep_timeout_s = 60.0;  ///< kLockstep: waiting longer for the learner fails the run
};

/// Throws std::invalid_argument naming the setting that is out of range.
void validate(const SafetyConfig& s);

/// What happened, as the fast thread reports it (RunObservers::events, RunResult::events).
struct AxisEvent {
  enum class Kind : std::uint8_t {
    kState,            ///< a transition: from -> to, with its cause
    kTrip,             ///< a watchdog tripped: cause, value (what it measured)
    kFrameRefused,     ///< a sensor frame refused, the last valid one held (the first of a run)
    kSetpointRefused,  ///< a setpoint refused, the last valid one held (the first of a run)
    kTicksSkipped,     ///< an overrun: value ticks skipped to the next deadline
    kLearnerDegraded,  ///< compensation frozen on the last good snapshot: cause in `value` (1 fault, 2 stall)
  };
  std::uint64_t tick = 0;
  Kind kind = Kind::kState;
  AxisState from = AxisState::kDisabled;
  AxisState to = AxisState::kDisabled;
  StopCause cause = StopCause::kNone;
  double value = 0.0;
};
/// "state", "trip", "frame refused", ...
const char* event_kind_name(AxisEvent::Kind k) noexcept;

/// How the axis ended a run.
struct StopReport {
  AxisState final_state = AxisState::kDisabled;
  StopCause cause = StopCause::kNone;
  std::uint64_t stop_tick = 0;      ///< the tick the stop began
  std::uint64_t hold_tick = 0;      ///< the first tick of mode kHold or kBrake after it
  std::uint64_t brake_tick = 0;     ///< the first tick of mode kBrake after it
  std::uint64_t last_tick = 0;      ///< the tick that wrote the last command
  std::uint64_t tail_ticks = 0;     ///< ticks run after the run's last tick (the stop after done)
  std::uint64_t skipped_ticks = 0;  ///< kRealtime: ticks skipped after overruns
  std::uint64_t frames_refused = 0;
  std::uint64_t setpoints_refused = 0;
  std::uint64_t commands_limited = 0;
  bool learner_degraded = false;  ///< compensation froze on the last good snapshot
};

/// Requests to a running axis from any thread (a signal-handling thread, an operator's topic);
/// read by the fast thread once per tick. Lock-free.
class AxisControl {
 public:
  /// Asks the axis for an orderly stop (StopCause::kRequested).
  void request_stop() noexcept { stop_.store(true, std::memory_order_relaxed); }
  /// Asks for it at `tick` of the run (at once if the run is past it): an operator's stop that
  /// a stepped run takes at the same tick every time.
  void request_stop_at(std::uint64_t tick) noexcept { stop_at_.store(tick, std::memory_order_relaxed); }
  /// Whether a stop is asked for at `tick`.
  [[nodiscard]] bool stop_requested(std::uint64_t tick) const noexcept {
    return stop_.load(std::memory_order_relaxed) || tick >= stop_at_.load(std::memory_order_relaxed);
  }
  [[nodiscard]] bool stop_requested() const noexcept { return stop_.load(std::memory_order_relaxed); }
  /// The axis's state as the fast thread last set it.
  [[nodiscard]] AxisState state() const noexcept { return state_.load(std::memory_order_relaxed); }
  void set_state_from_rt(AxisState s) noexcept { state_.store(s, std::memory_order_relaxed); }
  /// The fast thread's heartbeat: how many ticks it has run since the control was made (one
  /// more at the end of every tick, whatever the state). A watchdog on another thread reads it
  /// to tell a ticking axis from a hung one (the service's systemd watchdog, docs/deploy.md).
  [[nodiscard]] std::uint64_t heartbeat() const noexcept { return beats_.load(std::memory_order_relaxed); }
  void beat_from_rt() noexcept { beats_.store(beats_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed); }

 private:
  static_assert(std::atomic<AxisState>::is_always_lock_free);
  alignas(kFalseSharingRange) std::atomic<bool> stop_{false};                       // written by any thread
  alignas(kFalseSharingRange) std::atomic<AxisState> state_{AxisState::kDisabled};  // by the fast thread
  std::atomic<std::uint64_t> beats_{0};                                             // by the fast thread
  std::atomic<std::uint64_t> stop_at_{UINT64_MAX};                                  // by any thread
};

}  // namespace ehlc::rt
