// The axis's safety for the plants io knows (axis_safety.h).
#include "ehlc/io/files/axis_safety.h"

#include <cmath>
#include <iomanip>
#include <sstream>

namespace ehlc::io {

rt::SafetyConfig safety_for(const plant::ActuatorParams& p) {
  rt::SafetyConfig s;
  const double margin = 0.02 * p.stroke_m;
  s.soft_limits = true;
  s.position_min_m = margin;
  s.position_max_m = p.stroke_m - margin;
  s.sensor_position_min_m = -0.05 * p.stroke_m;
  s.sensor_position_max_m = 1.05 * p.stroke_m;
  // The piston's top speed is the pump's flow into the smaller area, with a margin for noise.
  const double rod_area = std::acos(-1.0) / 4.0 * (p.bore_m * p.bore_m - p.rod_m * p.rod_m);
  s.sensor_speed_max_m_s = 4.0 * p.displacement_m3_rad * p.max_speed_rad_s / rod_area;
  s.sensor_motor_speed_max_rad_s = 2.0 * p.max_speed_rad_s;
  s.command_limit_rad_s = p.max_speed_rad_s;
  return s;
}

namespace {

std::string at(std::uint64_t tick, double period_s) {
  std::ostringstream o;
  o << "tick " << tick << " (" << std::fixed << std::setprecision(3) << static_cast<double>(tick) * period_s << " s)";
  return o.str();
}

}  // namespace

std::string describe(const rt::AxisEvent& e, double period_s) {
  std::ostringstream o;
  o << at(e.tick, period_s) << ": ";
  using Kind = rt::AxisEvent::Kind;
  switch (e.kind) {
    case Kind::kState:
      o << rt::axis_state_name(e.from) << " -> " << rt::axis_state_name(e.to);
      if (e.cause != rt::StopCause::kNone) {
        o << " (" << rt::stop_cause_name(e.cause) << ")";
      } else if (e.from == rt::AxisState::kDisabled) {
        o << " (the run's enable)";
      } else if (e.from == rt::AxisState::kEnabling) {
        o << " (released)";
      }
      break;
    case Kind::kTrip: o << "trip: " << rt::stop_cause_name(e.cause) << " (" << e.value << ")"; break;
    case Kind::kFrameRefused: o << "a sensor frame refused, the last valid one held (y = " << e.value << " m)"; break;
    case Kind::kSetpointRefused: o << "a setpoint refused (not finite), the last valid one held"; break;
    case Kind::kTicksSkipped: o << "overrun: " << e.value << " ticks skipped to the next deadline"; break;
    case Kind::kLearnerDegraded:
      o << "learner " << (e.value > 1.5 ? "stalled" : "failed") << ": compensation frozen on the last good snapshot";
      break;
  }
  return o.str();
}

std::string describe(const rt::StopReport& r, double period_s) {
  std::ostringstream o;
  o << rt::axis_state_name(r.final_state) << " (" << rt::stop_cause_name(r.cause) << ")";
  if (r.cause == rt::StopCause::kNone) return o.str();
  o << ": stop from " << at(r.stop_tick, period_s);
  if (r.hold_tick > 0) o << ", held from tick " << r.hold_tick;
  if (r.brake_tick > 0) o << ", valve from tick " << r.brake_tick;
  o << ", last command at tick " << r.last_tick;
  if (r.skipped_ticks > 0) o << "; " << r.skipped_ticks << " ticks skipped after overruns";
  if (r.frames_refused > 0) o << "; " << r.frames_refused << " frames refused";
  if (r.setpoints_refused > 0) o << "; " << r.setpoints_refused << " setpoints refused";
  if (r.commands_limited > 0) o << "; " << r.commands_limited << " commands limited";
  if (r.learner_degraded) o << "; learner degraded";
  return o.str();
}

int exit_code(const rt::StopReport& r) noexcept {
  if (rt::is_fault(r.cause)) return kExitTripped;
  if (r.cause == rt::StopCause::kRequested) return kExitStopped;
  return 0;
}

}  // namespace ehlc::io
