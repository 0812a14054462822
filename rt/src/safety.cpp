#include "ehlc/rt/safety.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace ehlc::rt {

const char* axis_state_name(AxisState s) noexcept {
  switch (s) {
    case AxisState::kDisabled: return "disabled";
    case AxisState::kEnabling: return "enabling";
    case AxisState::kRunning: return "running";
    case AxisState::kStopping: return "stopping";
    case AxisState::kHolding: return "holding";
    case AxisState::kBraking: return "braking";
    case AxisState::kFaulted: return "faulted";
  }
  return "?";
}

const char* stop_cause_name(StopCause c) noexcept {
  switch (c) {
    case StopCause::kNone: return "none";
    case StopCause::kDone: return "done";
    case StopCause::kRequested: return "stop requested";
    case StopCause::kPlantGone: return "plant gone";
    case StopCause::kSensorInvalid: return "sensor invalid";
    case StopCause::kSensorStale: return "sensor stale";
    case StopCause::kCommandInvalid: return "command not finite";
    case StopCause::kOverruns: return "deadline overruns";
    case StopCause::kSoftLimit: return "soft position limit";
    case StopCause::kSetpointInvalid: return "setpoint invalid";
    case StopCause::kTimeout: return "lockstep timeout";
    case StopCause::kDriveHeld: return "drive held";
  }
  return "?";
}

const char* event_kind_name(AxisEvent::Kind k) noexcept {
  switch (k) {
    case AxisEvent::Kind::kState: return "state";
    case AxisEvent::Kind::kTrip: return "trip";
    case AxisEvent::Kind::kFrameRefused: return "frame refused";
    case AxisEvent::Kind::kSetpointRefused: return "setpoint refused";
    case AxisEvent::Kind::kTicksSkipped: return "ticks skipped";
    case AxisEvent::Kind::kLearnerDegraded: return "learner degraded";
  }
  return "?";
}

namespace {

void require(bool ok, const char* name, const char* rule) {
  if (!ok) throw std::invalid_argument(std::string("safety setting ") + name + " " + rule);
}

bool nonnegative(double v) { return std::isfinite(v) && v >= 0; }
bool positive(double v) { return std::isfinite(v) && v > 0; }

}  // namespace

void validate(const SafetyConfig& s) {
  require(positive(s.stop_deceleration_m_s2), "stop_deceleration_m_s2", "must be > 0");
  require(nonnegative(s.hold_s) && s.hold_s <= 60, "hold_s", "must be in [0, 60] s");
  require(nonnegative(s.brake_engage_s) && s.brake_engage_s <= 10, "brake_engage_s", "must be in [0, 10] s");
  require(nonnegative(s.enable_s) && s.enable_s <= 10, "enable_s", "must be in [0, 10] s");
  require(std::isfinite(s.position_min_m) && std::isfinite(s.position_max_m) && s.position_min_m < s.position_max_m,
          "position_min_m", "must be finite and below position_max_m");
  require(std::isfinite(s.sensor_position_min_m) && std::isfinite(s.sensor_position_max_m) &&
              s.sensor_position_min_m < s.sensor_position_max_m,
          "sensor_position_min_m", "must be finite and below sensor_position_max_m");
  require(positive(s.sensor_speed_max_m_s), "sensor_speed_max_m_s", "must be > 0");
  require(positive(s.sensor_motor_speed_max_rad_s), "sensor_motor_speed_max_rad_s", "must be > 0");
  require(s.invalid_frames_trip >= 1, "invalid_frames_trip", "must be >= 1");
  require(positive(s.sensor_timeout_s), "sensor_timeout_s", "must be > 0");
  require(positive(s.command_limit_rad_s), "command_limit_rad_s", "must be > 0");
  require(s.overruns_trip >= 1, "overruns_trip", "must be >= 1");
  require(positive(s.setpoint_speed_max_m_s), "setpoint_speed_max_m_s", "must be > 0");
  require(positive(s.setpoint_accel_max_m_s2), "setpoint_accel_max_m_s2", "must be > 0");
  require(positive(s.setpoint_jerk_max_m_s3), "setpoint_jerk_max_m_s3", "must be > 0");
  require(s.invalid_setpoints_trip >= 1, "invalid_setpoints_trip", "must be >= 1");
  require(positive(s.learner_stall_s), "learner_stall_s", "must be > 0");
  require(positive(s.lockstep_timeout_s), "lockstep_timeout_s", "must be > 0");
}

}  // namespace ehlc::rt
