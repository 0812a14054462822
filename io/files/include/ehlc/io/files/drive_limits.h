// The drive's own limits: what the plant side enforces whatever the network says (defence in
// depth; docs/dds.md, "The plant side's own limits"). They are the drive's configuration, not the
// scenario's controller section: `ehlc plant-node --drive FILE` ([drive] table), by default
// derived from the plant's parameters. They live in the plant node (io), not in the simulator,
// so in-process runs and their command hashes do not move, and they are not in the run
// description's parameter hash: the controller neither knows nor needs a drive's limits, as it
// does not know a real drive's.
//
//   window     a position range in which the drive runs; the braking check keeps it there
//   speed      the piston's speed from the drive's own measurement, beyond which it holds
//   braking    v^2 / 2a + v t_reaction from the drive's own position and speed to the window's
//              edge it moves towards: when that reaches the edge it holds at once (the pump to
//              zero, the load-holding valve closed), rather than clamping at the edge
//   commands   a motor speed command is limited to the drive's rated speed; one that is not
//              finite is not applied (the last one stays), one beyond the command range is
//              limited and counted; a run of either holds the drive
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "ehlc/io/base/config.h"
#include "ehlc/plant/actuator.h"

namespace ehlc::io {

struct DriveLimits {
  double position_min_m = 0.0;  ///< the window
  double position_max_m = 0.0;
  double max_speed_m_s = 0.0;              ///< |v| beyond this holds (overspeed)
  double braking_deceleration_m_s2 = 0.0;  ///< the deceleration the braking check counts on
  double reaction_s = 0.0;                 ///< from the check to the valve seated
  double max_motor_speed_rad_s = 0.0;      ///< commands are limited to this
  double command_range_rad_s = 0.0;        ///< |command| beyond this is out of range
  std::uint32_t bad_commands_trip = 5;     ///< commands not finite or out of range in a row that hold
};

/// From the plant's parameters and period: the window 1 % of the stroke inside each end (the
/// controller's soft limits are 2 %, io/files/axis_safety.h), 1.5x the top piston speed (retracting,
/// into the annulus), braking at the motor's torque-limited deceleration through the cap side
/// (top_piston_acceleration_m_s2: the valve alone stops it sooner), a reaction of the valve's
/// engage time and two periods, the motor's rated speed, a command range of twice it (a
/// frame's motor speed is refused beyond the same, axis_safety.h), 5 bad commands in a row.
DriveLimits default_drive_limits(const plant::ActuatorParams& p, double period_s);

/// The [drive] table of a drive file: every key optional, over `defaults`; unknown keys and a
/// window outside [0, stroke] or empty are refused (ConfigError naming the file and key).
DriveLimits read_drive_limits(const ConfigTable& root, const DriveLimits& defaults, double stroke_m);
DriveLimits load_drive_limits(const std::filesystem::path& file, const DriveLimits& defaults, double stroke_m);

/// "window 2.500-247.500 mm, speed 119.4 mm/s, braking at 1.14 m/s2 after 32.0 ms, commands to
/// 157.08 rad/s (range 314.16), 5 bad in a row hold".
std::string describe(const DriveLimits& d);

/// Why the drive holds from its own measurement of position `y_m` and speed `v_m_s`.
enum class DriveTrip : std::uint8_t { kNone, kOverspeed, kWindow, kBraking };
const char* drive_trip_name(DriveTrip t) noexcept;

/// How far the drive travels from speed v before it stands, as the braking check reckons it.
[[nodiscard]] double stopping_distance_m(const DriveLimits& d, double v_m_s) noexcept;
/// kOverspeed beyond the speed limit; kWindow outside the window and moving further out (or a
/// measurement that is not finite); kBraking when the stopping distance reaches the edge it
/// moves towards.
[[nodiscard]] DriveTrip check_motion(const DriveLimits& d, double y_m, double v_m_s) noexcept;

/// A command as the drive takes it.
enum class CommandFault : std::uint8_t { kNone, kNotFinite, kOutOfRange };
const char* command_fault_name(CommandFault f) noexcept;
[[nodiscard]] CommandFault check_command(const DriveLimits& d, double omega_rad_s) noexcept;

/// The drive's check of one run's commands from its bound controller: a command not finite is
/// not applied (the last one stays), one beyond the command range is limited to the rated speed
/// and counted, any other limited to it; bad_commands_trip bad ones in a row hold the drive.
class CommandGuard {
 public:
  explicit CommandGuard(const DriveLimits& d) noexcept : d_(d) {}
  struct Taken {
    CommandFault fault = CommandFault::kNone;
    bool apply = false;  ///< false: not finite, the last command stays
    double omega = 0.0;  ///< what to apply, limited to the rated speed
  };
  Taken take(double omega_rad_s) noexcept;
  /// bad_commands_trip bad commands came in a row (stays true).
  [[nodiscard]] bool tripped() const noexcept { return tripped_; }
  [[nodiscard]] CommandFault trip_fault() const noexcept { return trip_fault_; }
  [[nodiscard]] std::uint64_t not_finite() const noexcept { return not_finite_; }
  [[nodiscard]] std::uint64_t out_of_range() const noexcept { return out_of_range_; }

 private:
  DriveLimits d_;
  std::uint32_t in_a_row_ = 0;
  bool tripped_ = false;
  CommandFault trip_fault_ = CommandFault::kNone;
  std::uint64_t not_finite_ = 0;
  std::uint64_t out_of_range_ = 0;
};

/// The load after a hold, for the report: where it held, how far it went on, where it came to
/// stand (the first period slower than 0.5 mm/s) and how far it moved after that.
class HoldWatch {
 public:
  void start(const char* cause, std::uint64_t step, double y_m, double time_s) noexcept;
  void update(double y_m, double v_m_s, double time_s) noexcept;
  [[nodiscard]] bool active() const noexcept { return cause_ != nullptr; }
  /// Why it holds ("watchdog", "braking", ...); nullptr while it does not.
  [[nodiscard]] const char* cause() const noexcept { return cause_; }
  /// "<cause> hold from step N at y = Y mm: moved X mm in S s, valve closed; ..." (y_m, time_s,
  /// valve: the end's).
  [[nodiscard]] std::string describe(double y_m, double time_s, bool valve_closed, const DriveLimits& d) const;

 private:
  const char* cause_ = nullptr;
  std::uint64_t step_ = 0;
  double y_m_ = 0.0, time_s_ = 0.0;
  double low_m_ = 0.0, high_m_ = 0.0;
  bool stood_ = false;
  double stood_y_m_ = 0.0, stood_s_ = 0.0;
};

}  // namespace ehlc::io
