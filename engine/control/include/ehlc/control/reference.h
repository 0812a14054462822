// Position references a control run tracks: a sine or a triangle wave about a centre. Both
// start at the centre, rising; the triangle has the sine's amplitude and period, with straight
// ramps. With centre c, amplitude A and frequency f:
//
//     sine:      y = c + A sin(2 pi f t),   v = 2 pi f A cos(2 pi f t),   a = -(2 pi f)^2 A sin(2 pi f t)
//     triangle:  y = c + A u(phase),        v = +-4 A f,                   (a is impulsive at the corners)
//
// where phase = f t mod 1 and u rises from 0 to 1 over the first quarter, falls to -1 by the
// third and rises back to 0.
#pragma once

#include <cstdint>

#include "ehlc/control/signals.h"

namespace ehlc::control {

struct Reference {
  enum class Shape : std::uint8_t { kSine, kTriangle };
  Shape shape = Shape::kSine;
  double centre_m = 0.125;
  double amplitude_m = 0.05;
  double frequency_hz = 0.1;

  // [rt-begin] evaluated by the fast thread's setpoint source
  /// The position at t.
  [[nodiscard]] double at(double t_s) const noexcept;
  /// Position, velocity and (for the sine) acceleration at t.
  [[nodiscard]] Setpoint setpoint(double t_s) const noexcept;
  // [rt-end]
  [[nodiscard]] double period_s() const noexcept { return 1.0 / frequency_hz; }
};

/// "sine" or "triangle".
const char* shape_name(Reference::Shape s) noexcept;

}  // namespace ehlc::control
