// The plant node's drive (plant_node_impl.h): the command applied as the drive's contract says,
// the drive's own limits watched, and its hold, whatever its cause.
#include "plant_node_impl.h"

#include <algorithm>
#include <iomanip>
#include <ostream>
#include <sstream>
#include <string>

#include "ehlc/io/files/drive_limits.h"

namespace ehlc::io::plant_node {

void Node::apply(plant::Actuator& a, const Taken& t) {
  if (!t.drive.apply) return;
  u_ = t.drive.omega;
  at_rest_ = at_rest(t);
  a.command_holding_valve(dds::to_command(t.command).mode == control::CommandMode::kBrake);
}

bool Node::at_rest(const Taken& t) noexcept {
  return t.drive.apply && t.drive.omega == 0.0 && dds::to_command(t.command).mode == control::CommandMode::kBrake;
}

void Node::watchdog_expired(plant::Actuator& a) {
  if (!at_rest_) {
    watchdog_hold(a);
    return;
  }
  if (resting_silent_) return;
  resting_silent_ = true;
  out_ << "plant     step " << steps_ << ": no command for " << o_.watchdog_periods
       << " periods, the drive at rest as its controller left it (COMMAND_BRAKE, pump speed 0): not held; "
          "a command to move holds it\n"
       << std::flush;
}

void Node::at_command(plant::Actuator& a, const Taken& t) {
  if (resting_silent_ && !at_rest(t)) {
    ++watchdog_trips_;
    hold(a, "watchdog",
         "command watchdog: a command to move after more than " + std::to_string(o_.watchdog_periods) +
             " periods without one, the drive at rest");
    return;
  }
  apply(a, t);
}

void Node::hold(plant::Actuator& a, const char* cause, const std::string& why) {
  u_ = 0.0;
  a.command_holding_valve(true);
  hold_.start(cause, steps_, a.state()[plant::Actuator::kX], a.time_s());
  const std::string text = why + "; load-holding valve closed, pump speed 0 (DRIVE_HELD)";
  out_ << "plant     step " << steps_ << ": " << text << "\n" << std::flush;
  ep_.events.write(ehlc_EVENT_TRIP, run_index_, text);
}

void Node::watchdog_hold(plant::Actuator& a) {
  ++watchdog_trips_;
  hold(a, "watchdog", "command watchdog: no command for " + std::to_string(o_.watchdog_periods) + " periods");
}

void Node::command_hold(plant::Actuator& a) {
  hold(a, "command",
       std::to_string(limits_.bad_commands_trip) + " commands in a row " + command_fault_name(guard_.trip_fault()));
}

void Node::watch_motion(plant::Actuator& a) {
  const double y = a.state()[plant::Actuator::kX];
  const double v = a.state()[plant::Actuator::kV];
  low_m_ = std::min(low_m_, y);
  high_m_ = std::max(high_m_, y);
  if (held()) {
    hold_.update(y, v, a.time_s());
    return;
  }
  const DriveTrip t = check_motion(limits_, y, v);
  if (t == DriveTrip::kNone) return;
  std::ostringstream why;
  why << std::fixed << std::setprecision(3) << drive_trip_name(t) << " at y = " << y * 1e3 << " mm, v = " << v * 1e3
      << " mm/s (stopping distance " << stopping_distance_m(limits_, v) * 1e3 << " mm; the window "
      << limits_.position_min_m * 1e3 << "-" << limits_.position_max_m * 1e3 << " mm, speed limit "
      << limits_.max_speed_m_s * 1e3 << " mm/s)";
  hold(a, t == DriveTrip::kOverspeed ? "overspeed" : "braking", why.str());
}

}  // namespace ehlc::io::plant_node
