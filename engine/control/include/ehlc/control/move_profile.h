// Point-to-point moves from rest to rest over a distance d >= 0, with limits on the velocity
// V, the acceleration A and the jerk J (0: unlimited). One planner serves three references:
//
//     step:       V only (its rate limit) or nothing: a ramp at V, or a jump
//     trapezoid:  V and A: accelerate at A, cruise at V, brake at A
//     S-curve:    V, A and J: the standard 7-segment jerk-limited profile
//
// The S-curve's segments, with T_j the jerk time, T_a the constant-acceleration time and T_v
// the cruise: +J for T_j, a_p = J T_j for T_a, -J for T_j, 0 for T_v, then the same mirrored
// (-J, -a_p, +J). Accelerating from rest to the peak speed v_p takes
//
//     T_j = A / J,  T_a = v_p / A - A / J       when v_p J >= A^2 (the acceleration reaches A)
//     T_j = sqrt(v_p / J),  T_a = 0             otherwise (a_p = J T_j < A)
//
// and covers v_p (2 T_j + T_a) / 2. When twice that exceeds d there is no cruise and v_p is the
// speed that fills d exactly: v_p^2 / A + v_p A / J = d, or, when that v_p is below A^2 / J,
// v_p = (d^2 J / 4)^(1/3); with J unlimited (the trapezoid) v_p = sqrt(d A). Each segment is
// evaluated in closed form (y = y0 + v0 s + a0 s^2 / 2 + j s^3 / 6) and the braking half as the
// mirror of the accelerating one, so a move ends exactly at d with zero speed.
#pragma once

namespace ehlc::control {

/// Limits of a point-to-point move; 0 means unlimited.
struct MoveLimits {
  double velocity_m_s = 0.0;
  double acceleration_m_s2 = 0.0;
  double jerk_m_s3 = 0.0;
};

/// A move's position, velocity and acceleration, from its start.
struct MoveState {
  double y_m = 0.0;
  double v_m_s = 0.0;
  double a_m_s2 = 0.0;
};

/// A planned move: its segment durations and peaks (see the header comment).
struct MovePlan {
  double distance_m = 0.0;
  double peak_velocity_m_s = 0.0;        ///< v_p (0: a jump, no velocity limit)
  double peak_acceleration_m_s2 = 0.0;   ///< a_p (0: no acceleration limit)
  double jerk_m_s3 = 0.0;                ///< J (0: no jerk limit)
  double jerk_s = 0.0;                   ///< T_j
  double constant_acceleration_s = 0.0;  ///< T_a
  double cruise_s = 0.0;                 ///< T_v

  [[nodiscard]] double accelerating_s() const noexcept { return 2.0 * jerk_s + constant_acceleration_s; }
  [[nodiscard]] double duration_s() const noexcept { return 2.0 * accelerating_s() + cruise_s; }

  // [rt-begin] evaluated by the fast thread's setpoint source
  /// The state tau after the start: at rest at 0 until tau > 0, at rest at d from the end on.
  [[nodiscard]] MoveState at(double tau_s) const noexcept;
  // [rt-end]

 private:
  [[nodiscard]] MoveState accelerating(double tau_s) const noexcept;
};

// [rt-begin] planned by the fast thread's setpoint source
/// The fastest move over `distance_m` within `limits` (a distance <= 0, or no velocity limit:
/// a jump).
[[nodiscard]] MovePlan plan_move(double distance_m, const MoveLimits& limits) noexcept;
// [rt-end]

}  // namespace ehlc::control
