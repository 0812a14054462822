#include "ehlc/control/reference.h"

#include <cmath>
#include <numbers>

namespace ehlc::control {

// [rt-begin] the reference, evaluated every tick
double Reference::at(double t_s) const noexcept {
  if (shape == Shape::kSine) return centre_m + amplitude_m * std::sin(2.0 * std::numbers::pi * frequency_hz * t_s);
  // Phase in [0, 1) from the rising zero crossing: up for the first quarter, down for half,
  // up again for the last quarter.
  const double cycles = frequency_hz * t_s;
  const double phase = cycles - std::floor(cycles);
  const double unit = phase < 0.25 ? 4.0 * phase : (phase < 0.75 ? 2.0 - 4.0 * phase : 4.0 * phase - 4.0);
  return centre_m + amplitude_m * unit;
}

Setpoint Reference::setpoint(double t_s) const noexcept {
  Setpoint s;
  s.has_velocity = true;
  if (shape == Shape::kSine) {
    // w t is evaluated as in at(), so the position has the same bits.
    const double w = 2.0 * std::numbers::pi * frequency_hz;
    const double sin_wt = std::sin(w * t_s);
    s.y_m = centre_m + amplitude_m * sin_wt;
    s.v_m_s = amplitude_m * w * std::cos(w * t_s);
    s.a_m_s2 = -amplitude_m * w * w * sin_wt;
    s.has_acceleration = true;
    return s;
  }
  s.y_m = at(t_s);
  const double cycles = frequency_hz * t_s;
  const double phase = cycles - std::floor(cycles);
  const double slope = 4.0 * amplitude_m * frequency_hz;
  s.v_m_s = phase < 0.25 || phase >= 0.75 ? slope : -slope;
  return s;
}
// [rt-end]

const char* shape_name(Reference::Shape s) noexcept { return s == Reference::Shape::kSine ? "sine" : "triangle"; }

}  // namespace ehlc::control
