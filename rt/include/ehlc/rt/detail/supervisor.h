// Internal to the runtime: the axis state machine and its watchdogs (safety.h), on the fast
// thread. Law-independent: it checks frames, setpoints and commands, keeps the state, and says
// what the law is to track in each state; FastTick (fast_tick.h) asks the law for the command.
#pragma once

#include <cmath>
#include <cstdint>

#include "ehlc/control/signals.h"
#include "ehlc/rt/config.h"
#include "ehlc/rt/safety.h"
#include "ehlc/rt/spsc_ring.h"

namespace ehlc::rt::detail {

/// Fast-thread events to the slow side: dropped (and counted) when the consumer lags 64.
using EventRing = SpscRing<AxisEvent, 64>;

/// Rate, acceleration and jerk limits on a position setpoint (SafetyConfig::limit_setpoints):
/// it follows the target with the speed that can still stop at it, within the limits.
class SetpointLimiter {
 public:
  SetpointLimiter(const SafetyConfig& s, double period_s) noexcept
      : v_max_(s.setpoint_speed_max_m_s),
        a_max_(s.setpoint_accel_max_m_s2),
        j_max_(s.setpoint_jerk_max_m_s3),
        dt_(period_s) {}
  // [rt-begin] the fast thread, every tick
  /// The limited setpoint towards `target`, starting from `start_y_m` (the piston) at rest.
  control::Setpoint limit_from_rt(const control::Setpoint& target, double start_y_m) noexcept {
    if (!started_) {
      y_ = start_y_m;
      started_ = true;
    }
    const double e = target.y_m - y_;
    const double reach = std::sqrt(2.0 * a_max_ * std::abs(e));  // the speed that still stops at the target
    double v_want = e >= 0 ? std::fmin(v_max_, reach) : -std::fmin(v_max_, reach);
    if (target.has_velocity && std::abs(e) < v_max_ * dt_) v_want = clamp(target.v_m_s, -v_max_, v_max_);
    double a_want = clamp((v_want - v_) / dt_, -a_max_, a_max_);
    a_ = a_ + clamp(a_want - a_, -j_max_ * dt_, j_max_ * dt_);
    v_ = clamp(v_ + a_ * dt_, -v_max_, v_max_);
    y_ += v_ * dt_;
    return {y_, v_, a_, true, true};
  }
  // [rt-end]

 private:
  static double clamp(double x, double lo, double hi) noexcept { return x < lo ? lo : (x > hi ? hi : x); }
  double v_max_, a_max_, j_max_, dt_;
  double y_ = 0.0, v_ = 0.0, a_ = 0.0;
  bool started_ = false;
};

class Supervisor {
 public:
  Supervisor(const SafetyConfig& s, const LoopConfig& loop, EventRing* events, AxisControl* control) noexcept
      : s_(s),
        dt_(static_cast<double>(loop.period_ns) * 1e-9),
        realtime_(loop.mode == Mode::kRealtime),
        enable_ticks_(ticks_of(s.enable_s)),
        hold_ticks_(ticks_of(s.hold_s)),
        brake_ticks_(ticks_of(s.brake_engage_s)),
        stale_ticks_(ticks_of(s.sensor_timeout_s) > 0 ? ticks_of(s.sensor_timeout_s) : 1),
        max_stop_ticks_(ticks_of(max_stop_s(s)) + 2),
        limiter_(s, dt_),
        events_(events),
        control_(control) {}

  /// The longest controlled stop: from the largest speed a frame may report, at most 10 s.
  static double max_stop_s(const SafetyConfig& s) noexcept {
    const double t = s.sensor_speed_max_m_s / s.stop_deceleration_m_s2;
    return t < 10.0 ? t : 10.0;
  }

  // [rt-begin] the fast thread, every tick
  [[nodiscard]] AxisState state() const noexcept { return state_; }
  [[nodiscard]] bool running() const noexcept { return state_ == AxisState::kRunning; }
  /// The run is over: the stop has reached disabled or faulted and written its last command.
  [[nodiscard]] bool finished() const noexcept { return finished_; }
  [[nodiscard]] const StopReport& report() const noexcept { return report_; }
  [[nodiscard]] bool has_frame() const noexcept { return have_frame_; }

  /// A frame that arrived (fresh) and whether the law and the ranges accept it; false: hold
  /// the last valid frame. Trips on k refused in a row, or (kRealtime) on a stale sensor.
  bool frame_from_rt(std::uint64_t t, bool fresh, bool law_valid, const control::SensorFrame& f) noexcept {
    if (!fresh) {
      if (realtime_ && ++stale_ >= stale_ticks_) trip_from_rt(t, StopCause::kSensorStale, static_cast<double>(stale_));
      return false;
    }
    stale_ = 0;
    // The drive has taken the axis out of our hands (its watchdog, or a fault of its own): it
    // ignores our commands, so the run cannot go on, nor may the learner learn from it.
    if ((f.drive & control::kDriveHeld) != 0U) trip_from_rt(t, StopCause::kDriveHeld, 0.0);
    if (!law_valid || !in_range(f)) {
      ++report_.frames_refused;
      if (report_.frames_refused == 1) emit_from_rt({t, AxisEvent::Kind::kFrameRefused, state_, state_, {}, f.y_m});
      if (++refused_ >= s_.invalid_frames_trip)
        trip_from_rt(t, StopCause::kSensorInvalid, static_cast<double>(refused_));
      return false;
    }
    refused_ = 0;
    have_frame_ = true;
    return true;
  }

  /// Before the first valid frame there is nothing to act on: that counts as refused frames.
  void no_frame_yet_from_rt(std::uint64_t t) noexcept {
    if (have_frame_) return;
    if (++refused_ >= s_.invalid_frames_trip) trip_from_rt(t, StopCause::kSensorInvalid, static_cast<double>(refused_));
  }

  /// The setpoint as it arrived (`in`), into `out`: refused if not finite (the last valid one
  /// held), limited to the soft limits, and rate-limited on request. Written to `out` rather
  /// than returned: the caller's copy of a returned setpoint loaded it wider than it had been
  /// stored, which the store buffer cannot forward (a stall of a few ns every tick).
  void setpoint_from_rt(std::uint64_t t, const control::Setpoint& in, control::Setpoint& out) noexcept {
    const bool finite = std::isfinite(in.y_m) && (!in.has_velocity || std::isfinite(in.v_m_s)) &&
                        (!in.has_acceleration || std::isfinite(in.a_m_s2));
    if (!finite) {
      ++report_.setpoints_refused;
      if (report_.setpoints_refused == 1) emit_from_rt({t, AxisEvent::Kind::kSetpointRefused, state_, state_, {}, 0.0});
      if (++bad_setpoints_ >= s_.invalid_setpoints_trip) {
        trip_from_rt(t, StopCause::kSetpointInvalid, static_cast<double>(bad_setpoints_));
      }
      out = have_setpoint_ ? setpoint_ : control::Setpoint{last_y_, 0.0, 0.0, true, true};
      return;
    }
    bad_setpoints_ = 0;
    have_setpoint_ = true;
    control::Setpoint sp = in;
    if (s_.soft_limits && sp.y_m < s_.position_min_m) sp.y_m = s_.position_min_m;
    if (s_.soft_limits && sp.y_m > s_.position_max_m) sp.y_m = s_.position_max_m;
    if (s_.limit_setpoints) sp = limiter_.limit_from_rt(sp, last_y_);
    setpoint_ = sp;
    out = sp;
  }

  /// Once per tick after the frame: enable (the first tick with a valid frame), the requests
  /// from outside, the soft limits, and the stop's timers.
  void advance_from_rt(std::uint64_t t, const control::SensorFrame& f) noexcept {
    if (control_ != nullptr && control_->stop_requested(t)) stop_from_rt(t, StopCause::kRequested);
    switch (state_) {
      case AxisState::kDisabled:
        if (!stopped_ && have_frame_) {
          hold_y_ = f.y_m;
          enter_from_rt(t, enable_ticks_ > 0 ? AxisState::kEnabling : AxisState::kRunning, StopCause::kNone);
        }
        break;
      case AxisState::kEnabling:
        if (t - entered_ >= enable_ticks_) enter_from_rt(t, AxisState::kRunning, StopCause::kNone);
        break;
      case AxisState::kRunning:
        if (s_.soft_limits) check_limits_from_rt(t, f);
        break;
      case AxisState::kStopping: advance_ramp_from_rt(t); break;
      case AxisState::kHolding:
        if (t - entered_ >= hold_ticks_) {
          hold_while_braking_ = true;  // the hold goes on while the valve closes
          enter_from_rt(t, AxisState::kBraking, cause_);
        }
        break;
      case AxisState::kBraking:
        if (t - entered_ >= brake_ticks_)
          enter_from_rt(t, is_fault(cause_) ? AxisState::kFaulted : AxisState::kDisabled, cause_);
        break;
      case AxisState::kFaulted: break;
    }
    if (stopped_ && (state_ == AxisState::kDisabled || state_ == AxisState::kFaulted)) finished_ = true;
  }

  /// Starts the safe stop for `cause` (the first cause wins; a fault during a controlled stop
  /// that must go to the valve still does).
  void stop_from_rt(std::uint64_t t, StopCause cause) noexcept {
    if (finished_) return;
    if (stopped_) {
      if (goes_to_valve(cause) && state_ != AxisState::kFaulted && state_ != AxisState::kDisabled) {
        if (!is_fault(cause_)) cause_ = report_.cause = cause;  // a done or requested stop became a fault
        if (state_ == AxisState::kBraking) {
          hold_while_braking_ = false;  // nothing valid to hold with any more
        } else {
          to_valve_from_rt(t, cause);
        }
      }
      return;
    }
    stopped_ = true;
    cause_ = cause;
    report_.cause = cause;
    report_.stop_tick = t;
    if (cause == StopCause::kPlantGone) {
      // Nothing reaches the plant any more and nothing comes from it: one last command, the
      // valve at zero speed, in case it still listens.
      enter_from_rt(t, AxisState::kFaulted, cause);
      return;
    }
    if (state_ == AxisState::kDisabled || state_ == AxisState::kEnabling || goes_to_valve(cause) || !have_frame_) {
      to_valve_from_rt(t, cause);
      return;
    }
    // The ramp from the piston's position and speed (the speed as the frame reports it, limited).
    ramp_y_ = last_y_;
    ramp_v_ = clamp(last_v_, -s_.sensor_speed_max_m_s, s_.sensor_speed_max_m_s);
    enter_from_rt(t, AxisState::kStopping, cause);
  }

  /// A watchdog tripped: its event, once per cause (a condition that lasts would trip again
  /// every tick, and so would one that comes during the stop for another cause), and the stop.
  void trip_from_rt(std::uint64_t t, StopCause cause, double value) noexcept {
    const std::uint32_t bit = 1U << static_cast<std::uint32_t>(cause);
    if (finished_ || (tripped_ & bit) != 0) return;  // each trip once: its stop is under way
    tripped_ |= bit;
    emit_from_rt({t, AxisEvent::Kind::kTrip, state_, state_, cause, value});
    stop_from_rt(t, cause);
  }

  /// The frame in use this tick (for the ramp's start and the hold's position).
  void frame_in_use_from_rt(const control::SensorFrame& f) noexcept {
    last_y_ = f.y_m;
    last_v_ = (f.valid & control::kSignalVelocity) != 0 && std::isfinite(f.v_m_s) ? f.v_m_s : 0.0;
  }

  /// What the law is to track in stopping, holding, enabling and braking: the ramp, or the hold;
  /// with soft_limits, like every setpoint, never beyond them: there it stands at the limit. The
  /// ramp starts from the frame in use, which may say the piston is beyond them (a frame within
  /// the sensor range but past the soft limit trips it), and a ramp from a speed that trips them
  /// ends beyond them; tracked as it was, the stop drove the piston towards the stroke's end.
  [[nodiscard]] control::Setpoint stop_setpoint() const noexcept {
    const control::Setpoint sp = state_ == AxisState::kStopping
                                     ? control::Setpoint{ramp_y_, ramp_v_, ramp_a_, true, true}
                                     : control::Setpoint{hold_y_, 0.0, 0.0, true, true};
    if (s_.soft_limits && !(sp.y_m >= s_.position_min_m && sp.y_m <= s_.position_max_m)) {
      return {clamp(sp.y_m, s_.position_min_m, s_.position_max_m), 0.0, 0.0, true, true};
    }
    return sp;
  }
  /// Braking with the hold speed kept over the valve's engage time (not after a sensor loss).
  [[nodiscard]] bool brake_with_hold() const noexcept { return state_ == AxisState::kBraking && hold_while_braking_; }

  /// The command to write: a non-finite one never is (the valve instead, and a trip); a finite
  /// one beyond the limit is limited. Records the stop's first hold and brake ticks.
  control::Command final_command_from_rt(std::uint64_t t, control::Command c) noexcept {
    if (!std::isfinite(c.omega_ref_rad_s)) {
      trip_from_rt(t, StopCause::kCommandInvalid, 0.0);
      c = {0.0, control::CommandMode::kBrake};
    }
    const double lim = s_.command_limit_rad_s;
    if (c.omega_ref_rad_s > lim || c.omega_ref_rad_s < -lim) {
      c.omega_ref_rad_s = c.omega_ref_rad_s > lim ? lim : -lim;
      ++report_.commands_limited;
    }
    if (stopped_) {
      if (report_.hold_tick == 0 && c.mode != control::CommandMode::kRun) report_.hold_tick = t;
      if (report_.brake_tick == 0 && c.mode == control::CommandMode::kBrake) report_.brake_tick = t;
      report_.last_tick = t;
    }
    if (control_ != nullptr) {
      control_->set_state_from_rt(state_);
      control_->beat_from_rt();
    }
    return c;
  }

  /// kRealtime: a tick that ended after the next deadline; `skipped` ticks skipped to the next.
  void overrun_from_rt(std::uint64_t t, bool overran, std::uint64_t skipped) noexcept {
    if (skipped > 0) {
      report_.skipped_ticks += skipped;
      emit_from_rt({t, AxisEvent::Kind::kTicksSkipped, state_, state_, {}, static_cast<double>(skipped)});
    }
    overruns_in_row_ = overran ? overruns_in_row_ + 1 : 0;
    if (overran && overruns_in_row_ >= s_.overruns_trip) {
      trip_from_rt(t, StopCause::kOverruns, static_cast<double>(overruns_in_row_));
    }
  }

  void learner_degraded_from_rt(std::uint64_t t, double why) noexcept {
    if (report_.learner_degraded) return;
    report_.learner_degraded = true;
    emit_from_rt({t, AxisEvent::Kind::kLearnerDegraded, state_, state_, {}, why});
  }

  void count_tail_tick() noexcept { ++report_.tail_ticks; }
  // [rt-end]

  /// The report with the state the run ended in.
  [[nodiscard]] StopReport final_report() const noexcept {
    StopReport r = report_;
    r.final_state = state_;
    return r;
  }

 private:
  // [rt-begin] the fast thread, every tick
  [[nodiscard]] std::uint64_t ticks_of(double seconds) const noexcept {
    return seconds > 0 ? static_cast<std::uint64_t>(std::ceil(seconds / dt_ - 1e-9)) : 0;
  }
  static double clamp(double x, double lo, double hi) noexcept { return x < lo ? lo : (x > hi ? hi : x); }

  [[nodiscard]] bool in_range(const control::SensorFrame& f) const noexcept {
    if ((f.valid & control::kSignalPosition) != 0 &&
        !(f.y_m >= s_.sensor_position_min_m && f.y_m <= s_.sensor_position_max_m)) {
      return false;
    }
    if ((f.valid & control::kSignalVelocity) != 0 && !(std::abs(f.v_m_s) <= s_.sensor_speed_max_m_s)) return false;
    if ((f.valid & control::kSignalMotorSpeed) != 0 && !(std::abs(f.omega_rad_s) <= s_.sensor_motor_speed_max_rad_s)) {
      return false;
    }
    return true;
  }

  void check_limits_from_rt(std::uint64_t t, const control::SensorFrame& f) noexcept {
    const double v = last_v_;
    const double stop_at = f.y_m + v * std::abs(v) / (2.0 * s_.stop_deceleration_m_s2);
    if (stop_at > s_.position_max_m || stop_at < s_.position_min_m) trip_from_rt(t, StopCause::kSoftLimit, stop_at);
  }

  void advance_ramp_from_rt(std::uint64_t t) noexcept {
    const double dv = s_.stop_deceleration_m_s2 * dt_;
    if (std::abs(ramp_v_) <= dv || t - entered_ >= max_stop_ticks_) {
      ramp_v_ = 0.0;
      ramp_a_ = 0.0;
      hold_y_ = ramp_y_;
      enter_from_rt(t, AxisState::kHolding, cause_);
      return;
    }
    ramp_a_ = ramp_v_ > 0 ? -s_.stop_deceleration_m_s2 : s_.stop_deceleration_m_s2;
    ramp_v_ += ramp_a_ * dt_;
    ramp_y_ += ramp_v_ * dt_;
  }

  // `why`: the cause that sends the axis to the valve now (not always the stop's first).
  void to_valve_from_rt(std::uint64_t t, StopCause why) noexcept {
    hold_while_braking_ = !goes_to_valve(why) && have_frame_;
    hold_y_ = last_y_;
    enter_from_rt(t, AxisState::kBraking, cause_);
  }

  void enter_from_rt(std::uint64_t t, AxisState to, StopCause cause) noexcept {
    emit_from_rt({t, AxisEvent::Kind::kState, state_, to, cause, 0.0});
    state_ = to;
    entered_ = t;
  }

  void emit_from_rt(const AxisEvent& e) noexcept {
    if (events_ != nullptr) (void)events_->try_push(e);
  }
  // [rt-end]

  const SafetyConfig s_;
  const double dt_;
  const bool realtime_;
  const std::uint64_t enable_ticks_, hold_ticks_, brake_ticks_, stale_ticks_, max_stop_ticks_;
  SetpointLimiter limiter_;
  EventRing* events_;
  AxisControl* control_;
  AxisState state_ = AxisState::kDisabled;
  StopCause cause_ = StopCause::kNone;
  StopReport report_;
  std::uint64_t entered_ = 0;
  std::uint64_t stale_ = 0, refused_ = 0, bad_setpoints_ = 0, overruns_in_row_ = 0;
  std::uint32_t tripped_ = 0;  // a bit per StopCause that tripped
  control::Setpoint setpoint_{};
  double last_y_ = 0.0, last_v_ = 0.0;
  double ramp_y_ = 0.0, ramp_v_ = 0.0, ramp_a_ = 0.0, hold_y_ = 0.0;
  bool have_frame_ = false, have_setpoint_ = false, stopped_ = false, finished_ = false, hold_while_braking_ = false;
};

}  // namespace ehlc::rt::detail
