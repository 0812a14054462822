#include "ehlc/control/move_profile.h"

#include <algorithm>
#include <cmath>

namespace ehlc::control {
namespace {

struct Acceleration {
  double jerk_s = 0.0;
  double constant_s = 0.0;
  double peak_m_s2 = 0.0;
};

// [rt-begin] planned by the fast thread's setpoint source
// From rest to v_p within the acceleration and jerk limits (0: unlimited).
Acceleration accelerate_to(double v_p, double a, double j) noexcept {
  if (a <= 0.0) return {};
  if (j <= 0.0) return {0.0, v_p / a, a};
  if (v_p * j >= a * a) return {a / j, v_p / a - a / j, a};
  const double t_j = std::sqrt(v_p / j);
  return {t_j, 0.0, j * t_j};
}

// The peak speed of a move with no cruise: the one whose accelerating half covers d / 2.
double peak_speed_filling(double d, double a, double j) noexcept {
  if (j <= 0.0) return std::sqrt(d * a);
  const double a2_j = a * a / j;
  const double v_p = 0.5 * (-a2_j + std::sqrt(a2_j * a2_j + 4.0 * d * a));
  return v_p >= a2_j ? v_p : std::cbrt(d * d * j / 4.0);
}
}  // namespace

MovePlan plan_move(double distance_m, const MoveLimits& limits) noexcept {
  MovePlan p;
  p.distance_m = std::max(distance_m, 0.0);
  if (p.distance_m <= 0.0 || limits.velocity_m_s <= 0.0) return p;
  const double a = limits.acceleration_m_s2;
  const double j = a > 0.0 ? limits.jerk_m_s3 : 0.0;
  double v_p = limits.velocity_m_s;
  Acceleration up = accelerate_to(v_p, a, j);
  const bool cruises = v_p * (2.0 * up.jerk_s + up.constant_s) < p.distance_m;
  if (!cruises) {
    v_p = peak_speed_filling(p.distance_m, a, j);
    up = accelerate_to(v_p, a, j);
  }
  p.peak_velocity_m_s = v_p;
  p.peak_acceleration_m_s2 = up.peak_m_s2;
  p.jerk_m_s3 = j;
  p.jerk_s = up.jerk_s;
  p.constant_acceleration_s = up.constant_s;
  p.cruise_s = cruises ? std::max(0.0, (p.distance_m - v_p * p.accelerating_s()) / v_p) : 0.0;
  return p;
}

MoveState MovePlan::accelerating(double tau_s) const noexcept {
  const double a = peak_acceleration_m_s2;
  if (jerk_s <= 0.0) return {0.5 * a * tau_s * tau_s, a * tau_s, a};
  const double j = jerk_m_s3;
  if (tau_s <= jerk_s) return {j * tau_s * tau_s * tau_s / 6.0, 0.5 * j * tau_s * tau_s, j * tau_s};
  const double y1 = j * jerk_s * jerk_s * jerk_s / 6.0;
  const double v1 = 0.5 * j * jerk_s * jerk_s;
  if (tau_s <= jerk_s + constant_acceleration_s) {
    const double s = tau_s - jerk_s;
    return {y1 + v1 * s + 0.5 * a * s * s, v1 + a * s, a};
  }
  const double ta = constant_acceleration_s;
  const double y2 = y1 + v1 * ta + 0.5 * a * ta * ta;
  const double v2 = v1 + a * ta;
  const double s = tau_s - jerk_s - ta;
  return {y2 + v2 * s + 0.5 * a * s * s - j * s * s * s / 6.0, v2 + a * s - 0.5 * j * s * s, a - j * s};
}

MoveState MovePlan::at(double tau_s) const noexcept {
  if (tau_s <= 0.0) return {};
  const double total = duration_s();
  if (tau_s >= total) return {distance_m, 0.0, 0.0};
  const double up = accelerating_s();
  if (tau_s > total - up) {  // braking: the accelerating half mirrored
    const MoveState m = accelerating(total - tau_s);
    return {distance_m - m.y_m, m.v_m_s, -m.a_m_s2};
  }
  if (tau_s <= up) return accelerating(tau_s);
  const MoveState end = accelerating(up);
  return {end.y_m + peak_velocity_m_s * (tau_s - up), peak_velocity_m_s, 0.0};
}
// [rt-end]

}  // namespace ehlc::control
