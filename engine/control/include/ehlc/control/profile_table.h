// A position profile given as points (t_i, y_i[, v_i]), loaded before the run (io reads it from
// a CSV file) into a buffer of fixed capacity that the fast thread only reads. Between points
// the position is interpolated linearly,
//
//     y(t) = y_i + (y_{i+1} - y_i) s,   s = (t - t_i) / (t_{i+1} - t_i),
//
// and so is the velocity where the points give it; where they do not, the velocity is the
// segment's slope (y_{i+1} - y_i) / (t_{i+1} - t_i). Before the first point the profile holds
// the first position, after the last the last, at rest. No acceleration is given: a piecewise
// linear position has an impulsive one.
#pragma once

#include <array>
#include <cstddef>

#include "ehlc/control/signals.h"

namespace ehlc::control {

struct ProfileTable {
  static constexpr std::size_t kMaxPoints = 100000;  ///< 100 s at 1 kHz; 2.4 MB

  std::array<double, kMaxPoints> t_s{};  ///< strictly increasing
  std::array<double, kMaxPoints> y_m{};
  std::array<double, kMaxPoints> v_m_s{};  ///< where has_velocity
  std::size_t points = 0;
  bool has_velocity = false;

  // [rt-begin] evaluated by the fast thread's setpoint source
  /// The interpolated setpoint at t (a binary search: at most 17 steps).
  [[nodiscard]] Setpoint at(double t) const noexcept;
  /// t brought into the points' span, for a profile that repeats: t0 + (t - t0) mod duration.
  [[nodiscard]] double wrapped(double t) const noexcept;
  // [rt-end]

  [[nodiscard]] double duration_s() const noexcept { return points == 0 ? 0.0 : t_s[points - 1] - t_s[0]; }
  /// The lowest and highest positions, and the highest speed asked (the velocities given, or
  /// the steepest segment).
  [[nodiscard]] double lowest_m() const noexcept;
  [[nodiscard]] double highest_m() const noexcept;
  [[nodiscard]] double peak_speed_m_s() const noexcept;
};

}  // namespace ehlc::control
