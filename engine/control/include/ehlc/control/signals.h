// The signal vocabulary between an actuator and its controller, owned by no particular plant:
// what the sensors report (a sensor frame), what the axis is asked to do (a setpoint) and what
// the controller sends back (a command). The simulator's adapter, the DDS plant and the safe
// stop all speak it, so none of them has to change the runtime. SI units throughout.
#pragma once

#include <cmath>
#include <cstdint>

namespace ehlc::control {

/// Bits of SensorFrame::valid: which values of a frame were measured.
enum SensorSignal : std::uint32_t {
  kSignalPosition = 1U << 0,      ///< y_m
  kSignalVelocity = 1U << 1,      ///< v_m_s
  kSignalMotorSpeed = 1U << 2,    ///< omega_rad_s
  kSignalLoadPressure = 1U << 3,  ///< load_pressure_pa
  kSignalAccumulator = 1U << 4,   ///< accumulator_pa
  kSignalTemperature = 1U << 5,   ///< temperature_c
};

/// Bits of SensorFrame::drive: the drive's own state, as it reports it.
enum DriveStatus : std::uint32_t {
  /// The drive holds the load by itself (its command watchdog, or a fault of its own) and
  /// ignores commands: the controller trips (rt's "drive held").
  kDriveHeld = 1U << 0,
};

/// One sample of the actuator's sensors (the paper's Fig. 5: y, v, omega, and the load
/// pressure P_l where the rig measures it).
struct SensorFrame {
  std::uint64_t sequence = 0;      ///< the plant's sample counter
  std::int64_t plant_time_ns = 0;  ///< when the plant sampled it, on the plant's clock
  double y_m = 0.0;                ///< piston position y (0 = retracted)
  double v_m_s = 0.0;              ///< piston speed v, positive extending
  double omega_rad_s = 0.0;        ///< motor speed omega (the pump's), positive extending
  double load_pressure_pa = 0.0;   ///< P_l = p1 - p2, cap side minus rod side
  double accumulator_pa = 0.0;     ///< accumulator (charge) pressure
  double temperature_c = 0.0;      ///< oil temperature
  std::uint32_t valid = 0;         ///< SensorSignal bits of the values that were measured
  std::uint32_t drive = 0;         ///< DriveStatus bits (0: the drive follows the commands)

  // [rt-begin] the frame check, every tick
  /// Whether every signal of `signals` was measured and is a finite number.
  [[nodiscard]] bool has(std::uint32_t signals) const noexcept {
    if ((valid & signals) != signals) return false;
    const double values[] = {y_m, v_m_s, omega_rad_s, load_pressure_pa, accumulator_pa, temperature_c};
    for (std::uint32_t bit = 0; bit < 6; ++bit) {
      if ((signals & (1U << bit)) != 0 && !std::isfinite(values[bit])) return false;
    }
    return true;
  }
  // [rt-end]
};

/// What the axis is asked to do at one tick: a position, and its velocity and acceleration
/// where the reference has them (a sine has both; a triangle's acceleration is impulsive at
/// its corners, so it gives only the velocity).
struct Setpoint {
  double y_m = 0.0;     ///< position
  double v_m_s = 0.0;   ///< velocity, where has_velocity
  double a_m_s2 = 0.0;  ///< acceleration, where has_acceleration
  bool has_velocity = false;
  bool has_acceleration = false;
};

/// How the drive is to act on a command.
enum class CommandMode : std::uint8_t {
  kRun = 0,    ///< follow the motor speed command
  kHold = 1,   ///< hold the piston where it is, with the motor speed given (not zero: see law.h)
  kBrake = 2,  ///< close the load-holding valve (or apply the brake); the motor follows the speed given
};

/// The controller's output for one tick.
struct Command {
  double omega_ref_rad_s = 0.0;  ///< motor speed command
  CommandMode mode = CommandMode::kRun;
};

}  // namespace ehlc::control
