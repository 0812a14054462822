// The drive's own limits (drive_limits.h).
#include "ehlc/io/files/drive_limits.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <numbers>
#include <sstream>

#include "ehlc/io/base/text_file.h"
#include "ehlc/io/files/plant_config.h"

namespace ehlc::io {

DriveLimits default_drive_limits(const plant::ActuatorParams& p, double period_s) {
  DriveLimits d;
  d.position_min_m = 0.01 * p.stroke_m;
  d.position_max_m = 0.99 * p.stroke_m;
  const double annulus_m2 = std::numbers::pi / 4.0 * (p.bore_m * p.bore_m - p.rod_m * p.rod_m);
  d.max_speed_m_s = 1.5 * p.displacement_m3_rad * p.max_speed_rad_s / annulus_m2;
  d.braking_deceleration_m_s2 = top_piston_acceleration_m_s2(p);
  d.reaction_s = p.holding_valve_engage_s + 2.0 * period_s;
  d.max_motor_speed_rad_s = p.max_speed_rad_s;
  d.command_range_rad_s = 2.0 * p.max_speed_rad_s;
  return d;
}

DriveLimits read_drive_limits(const ConfigTable& root, const DriveLimits& defaults, double stroke_m) {
  DriveLimits d = defaults;
  if (!root.has("drive")) {
    root.reject_unknown_keys();
    return d;
  }
  const ConfigTable t = root.table("drive");
  d.position_min_m = t.number_or("position_min_m", d.position_min_m, 0.0, stroke_m);
  d.position_max_m = t.number_or("position_max_m", d.position_max_m, 0.0, stroke_m);
  if (d.position_max_m <= d.position_min_m) {
    throw ConfigError(t.where("position_max_m") + ": the window is empty (position_max_m " +
                      std::to_string(d.position_max_m) + " <= position_min_m " + std::to_string(d.position_min_m) +
                      ")");
  }
  d.max_speed_m_s = t.number_or("max_speed_m_s", d.max_speed_m_s, 1e-4, 100.0);
  d.braking_deceleration_m_s2 = t.number_or("braking_deceleration_m_s2", d.braking_deceleration_m_s2, 1e-3, 1e4);
  d.reaction_s = t.number_or("reaction_s", d.reaction_s, 0.0, 10.0);
  d.max_motor_speed_rad_s = t.number_or("max_motor_speed_rad_s", d.max_motor_speed_rad_s, 1e-3, 1e5);
  d.command_range_rad_s = t.number_or("command_range_rad_s", d.command_range_rad_s, d.max_motor_speed_rad_s, 1e6);
  d.bad_commands_trip = static_cast<std::uint32_t>(
      t.integer_or("bad_commands_trip", static_cast<std::int64_t>(d.bad_commands_trip), 1, 1'000'000));
  t.reject_unknown_keys();
  root.reject_unknown_keys();
  return d;
}

DriveLimits load_drive_limits(const std::filesystem::path& file, const DriveLimits& defaults, double stroke_m) {
  const std::string source = file.string();
  const toml::table doc = ConfigTable::parse(read_text_file(file, "drive file"), source);
  return read_drive_limits(ConfigTable(doc, source, ""), defaults, stroke_m);
}

std::string describe(const DriveLimits& d) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(3) << "window " << d.position_min_m * 1e3 << "-" << d.position_max_m * 1e3
    << " mm, speed " << std::setprecision(1) << d.max_speed_m_s * 1e3 << " mm/s, braking at " << std::setprecision(2)
    << d.braking_deceleration_m_s2 << " m/s2 after " << std::setprecision(1) << d.reaction_s * 1e3
    << " ms, commands to " << std::setprecision(2) << d.max_motor_speed_rad_s << " rad/s (range "
    << d.command_range_rad_s << "), " << d.bad_commands_trip << " bad in a row hold";
  return o.str();
}

const char* drive_trip_name(DriveTrip t) noexcept {
  switch (t) {
    case DriveTrip::kNone: return "none";
    case DriveTrip::kOverspeed: return "overspeed";
    case DriveTrip::kWindow: return "outside the window";
    case DriveTrip::kBraking: return "braking distance";
  }
  return "?";
}

double stopping_distance_m(const DriveLimits& d, double v_m_s) noexcept {
  const double v = std::abs(v_m_s);
  return v * d.reaction_s + v * v / (2.0 * d.braking_deceleration_m_s2);
}

DriveTrip check_motion(const DriveLimits& d, double y_m, double v_m_s) noexcept {
  if (!std::isfinite(y_m) || !std::isfinite(v_m_s)) return DriveTrip::kWindow;  // no measurement to trust
  if (std::abs(v_m_s) > d.max_speed_m_s) return DriveTrip::kOverspeed;
  // Outside the window (a piston parked on its end stop, say): at rest or back towards it only.
  if ((y_m > d.position_max_m && v_m_s > 0.0) || (y_m < d.position_min_m && v_m_s < 0.0)) return DriveTrip::kWindow;
  const double stop = stopping_distance_m(d, v_m_s);
  if ((v_m_s > 0.0 && y_m + stop >= d.position_max_m) || (v_m_s < 0.0 && y_m - stop <= d.position_min_m))
    return DriveTrip::kBraking;
  return DriveTrip::kNone;
}

const char* command_fault_name(CommandFault f) noexcept {
  switch (f) {
    case CommandFault::kNone: return "none";
    case CommandFault::kNotFinite: return "not finite";
    case CommandFault::kOutOfRange: return "out of range";
  }
  return "?";
}

CommandFault check_command(const DriveLimits& d, double omega_rad_s) noexcept {
  if (!std::isfinite(omega_rad_s)) return CommandFault::kNotFinite;
  if (std::abs(omega_rad_s) > d.command_range_rad_s) return CommandFault::kOutOfRange;
  return CommandFault::kNone;
}

CommandGuard::Taken CommandGuard::take(double omega_rad_s) noexcept {
  Taken t;
  t.fault = check_command(d_, omega_rad_s);
  t.apply = t.fault != CommandFault::kNotFinite;
  if (t.apply) t.omega = std::clamp(omega_rad_s, -d_.max_motor_speed_rad_s, d_.max_motor_speed_rad_s);
  if (t.fault == CommandFault::kNone) {
    in_a_row_ = 0;
    return t;
  }
  ++(t.fault == CommandFault::kNotFinite ? not_finite_ : out_of_range_);
  if (++in_a_row_ >= d_.bad_commands_trip && !tripped_) {
    tripped_ = true;
    trip_fault_ = t.fault;
  }
  return t;
}

void HoldWatch::start(const char* cause, std::uint64_t step, double y_m, double time_s) noexcept {
  cause_ = cause;
  step_ = step;
  y_m_ = low_m_ = high_m_ = y_m;
  time_s_ = time_s;
  stood_ = false;
}

void HoldWatch::update(double y_m, double v_m_s, double time_s) noexcept {
  if (!active()) return;
  low_m_ = std::min(low_m_, y_m);
  high_m_ = std::max(high_m_, y_m);
  if (!stood_ && std::abs(v_m_s) < 5e-4) {
    stood_ = true;
    stood_y_m_ = y_m;
    stood_s_ = time_s;
  }
}

std::string HoldWatch::describe(double y_m, double time_s, bool valve_closed, const DriveLimits& d) const {
  std::ostringstream o;
  o << std::fixed << std::setprecision(3) << cause_ << " hold from step " << step_ << " at y = " << y_m_ * 1e3
    << " mm: moved " << (y_m - y_m_) * 1e3 << " mm in " << time_s - time_s_ << " s, valve "
    << (valve_closed ? "closed" : "open") << "; between " << low_m_ * 1e3 << " and " << high_m_ * 1e3
    << " mm since (the window " << d.position_min_m * 1e3 << "-" << d.position_max_m * 1e3 << " mm)";
  if (stood_) {
    o << "; it stood at y = " << stood_y_m_ * 1e3 << " mm " << stood_s_ - time_s_ << " s after, and moved "
      << (y_m - stood_y_m_) * 1e3 << " mm in the " << time_s - stood_s_ << " s since";
  } else {
    o << "; it never stood";
  }
  return o.str();
}

}  // namespace ehlc::io
