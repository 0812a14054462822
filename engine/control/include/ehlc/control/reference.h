// Position references a control run tracks. The paper's two waves, a sine or a triangle about a
// centre: both start at the centre, rising; the triangle has the sine's amplitude and period,
// with straight ramps. With centre c, amplitude A and frequency f:
//
//     sine:      y = c + A sin(2 pi f t),   v = 2 pi f A cos(2 pi f t),   a = -(2 pi f)^2 A sin(2 pi f t)
//     triangle:  y = c + A u(phase),        v = +-4 A f,                   (a is impulsive at the corners)
//
// where phase = f t mod 1 and u rises from 0 to 1 over the first quarter, falls to -1 by the
// third and rises back to 0.
//
// The references users send beside them:
//
//     step, trapezoid, S-curve: point-to-point moves (move_profile.h) from c to the target and
//         back, one cycle per 1/f: out at the start of the first half period, back at the start
//         of the second, at rest in between. A step jumps, or ramps at its rate limit; the
//         trapezoid limits velocity and acceleration; the S-curve also the jerk.
//     multi-sine: y = c + sum_i A_i sin(2 pi f_i t), up to kMaxSines components.
//     chirp: y = c + A sin(phi(t)), with the instantaneous frequency phi'/(2 pi) rising (or
//         falling) linearly from f0 = frequency_hz to f1 = end_frequency_hz over sweep_s,
//         phi(t) = 2 pi (f0 t + (f1 - f0) t^2 / (2 T)), then held at f1 (phase continuous).
//     profile: points (t, y[, v]) interpolated linearly (profile_table.h), held after the last.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "ehlc/control/move_profile.h"
#include "ehlc/control/profile_table.h"
#include "ehlc/control/signals.h"

namespace ehlc::control {

struct Reference {
  enum class Shape : std::uint8_t { kSine, kTriangle, kStep, kTrapezoid, kSCurve, kMultiSine, kChirp, kProfile };
  static constexpr std::size_t kMaxSines = 8;

  Shape shape = Shape::kSine;
  double centre_m = 0.125;                         ///< the centre of a wave; where a move starts
  double amplitude_m = 0.05;                       ///< sine, triangle, chirp
  double frequency_hz = 0.1;                       ///< sine, triangle; a move's cycle (out and back); the chirp's f0
  double target_m = 0.175;                         ///< where a move goes
  MoveLimits limits{};                             ///< a move's limits (a step: velocity only, its rate limit)
  std::array<double, kMaxSines> amplitudes_m{};    ///< multi-sine: A_i
  std::array<double, kMaxSines> frequencies_hz{};  ///< multi-sine: f_i
  std::size_t sines = 0;                           ///< multi-sine: the components used
  double end_frequency_hz = 1.0;                   ///< chirp: f1
  double sweep_s = 10.0;                           ///< chirp: T
  /// profile: the points, owned by whoever loaded them (io), alive and unchanged for the run.
  const ProfileTable* profile = nullptr;
  bool repeat = false;  ///< profile: its points again from the first once they end (its ends meet)

  // [rt-begin] evaluated by the fast thread's setpoint source
  /// The position at t.
  [[nodiscard]] double at(double t_s) const noexcept;
  /// Position, and velocity and acceleration where the shape has them (not at a jump or a
  /// triangle's corners).
  [[nodiscard]] Setpoint setpoint(double t_s) const noexcept;
  // [rt-end]

  /// The period the metrics' periods follow: 1/f (a move's out-and-back cycle), a
  /// multi-sine's slowest component's, a chirp's at its end frequency, a profile's duration.
  [[nodiscard]] double period_s() const noexcept;
  /// What errors are measured against: the amplitude, a move's length, a multi-sine's peak
  /// (the sum of its amplitudes), half a profile's range.
  [[nodiscard]] double scale_m() const noexcept;
  /// The lowest and highest positions it reaches.
  [[nodiscard]] double lowest_m() const noexcept;
  [[nodiscard]] double highest_m() const noexcept;
  /// The highest speed it asks for (infinite for a step without a rate limit).
  [[nodiscard]] double peak_speed_m_s() const noexcept;
  /// A move's plan, out (or back: the same plan mirrored).
  [[nodiscard]] MovePlan move_plan() const noexcept;
  [[nodiscard]] bool is_move() const noexcept {
    return shape == Shape::kStep || shape == Shape::kTrapezoid || shape == Shape::kSCurve;
  }
};

/// "sine", "triangle", "step", "trapezoid", "s-curve", "multi-sine", "chirp" or "profile".
const char* shape_name(Reference::Shape s) noexcept;

}  // namespace ehlc::control
