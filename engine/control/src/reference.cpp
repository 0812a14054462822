#include "ehlc/control/reference.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace ehlc::control {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// [rt-begin] the reference, evaluated every tick
// Out from the centre to the target in the first half of each cycle, back in the second.
Setpoint move_setpoint(const Reference& r, double t_s) noexcept {
  const double cycles = r.frequency_hz * t_s;
  const double phase = cycles - std::floor(cycles);
  const bool back = phase >= 0.5;
  const double tau = (back ? phase - 0.5 : phase) / r.frequency_hz;
  const double direction = r.target_m >= r.centre_m ? 1.0 : -1.0;
  const MovePlan plan = r.move_plan();
  const MoveState m = plan.at(tau);
  Setpoint s;
  if (m.y_m >= plan.distance_m) {
    s.y_m = back ? r.centre_m : r.target_m;  // arrived: exactly there
  } else {
    s.y_m = back ? r.target_m - direction * m.y_m : r.centre_m + direction * m.y_m;
  }
  s.v_m_s = (back ? -direction : direction) * m.v_m_s;
  s.a_m_s2 = (back ? -direction : direction) * m.a_m_s2;
  // A jump has neither; a ramp's acceleration is impulsive at its corners.
  s.has_velocity = r.limits.velocity_m_s > 0.0;
  s.has_acceleration = s.has_velocity && r.shape != Reference::Shape::kStep;
  return s;
}

Setpoint multi_sine_setpoint(const Reference& r, double t_s) noexcept {
  Setpoint s;
  s.y_m = r.centre_m;
  const std::size_t n = std::min(r.sines, Reference::kMaxSines);
  for (std::size_t i = 0; i < n; ++i) {
    const double w = kTwoPi * r.frequencies_hz[i];
    const double sin_wt = std::sin(w * t_s);
    s.y_m += r.amplitudes_m[i] * sin_wt;
    s.v_m_s += r.amplitudes_m[i] * w * std::cos(w * t_s);
    s.a_m_s2 -= r.amplitudes_m[i] * w * w * sin_wt;
  }
  s.has_velocity = true;
  s.has_acceleration = true;
  return s;
}

// phi(t) = 2 pi (f0 t + (f1 - f0) t^2 / (2 T)) over the sweep, then 2 pi f1 more per second.
Setpoint chirp_setpoint(const Reference& r, double t_s) noexcept {
  const double f0 = r.frequency_hz;
  const double f1 = r.end_frequency_hz;
  const double sweep = r.sweep_s;
  const double rate = (f1 - f0) / sweep;  // df/dt during the sweep
  const bool sweeping = t_s < sweep;
  const double cycles = sweeping ? f0 * t_s + 0.5 * rate * t_s * t_s : 0.5 * (f0 + f1) * sweep + f1 * (t_s - sweep);
  const double f = sweeping ? f0 + rate * t_s : f1;
  const double phi = kTwoPi * cycles;
  const double w = kTwoPi * f;
  const double sin_phi = std::sin(phi);
  const double cos_phi = std::cos(phi);
  Setpoint s;
  s.y_m = r.centre_m + r.amplitude_m * sin_phi;
  s.v_m_s = r.amplitude_m * w * cos_phi;
  s.a_m_s2 = -r.amplitude_m * w * w * sin_phi + (sweeping ? r.amplitude_m * kTwoPi * rate * cos_phi : 0.0);
  s.has_velocity = true;
  s.has_acceleration = true;
  return s;
}
}  // namespace

double Reference::at(double t_s) const noexcept {
  if (shape == Shape::kSine) return centre_m + amplitude_m * std::sin(2.0 * std::numbers::pi * frequency_hz * t_s);
  if (shape != Shape::kTriangle) return setpoint(t_s).y_m;
  // Phase in [0, 1) from the rising zero crossing: up for the first quarter, down for half,
  // up again for the last quarter.
  const double cycles = frequency_hz * t_s;
  const double phase = cycles - std::floor(cycles);
  const double unit = phase < 0.25 ? 4.0 * phase : (phase < 0.75 ? 2.0 - 4.0 * phase : 4.0 * phase - 4.0);
  return centre_m + amplitude_m * unit;
}

Setpoint Reference::setpoint(double t_s) const noexcept {
  if (is_move()) return move_setpoint(*this, t_s);
  if (shape == Shape::kMultiSine) return multi_sine_setpoint(*this, t_s);
  if (shape == Shape::kChirp) return chirp_setpoint(*this, t_s);
  if (shape == Shape::kProfile) {
    return profile != nullptr ? profile->at(repeat ? profile->wrapped(t_s) : t_s) : Setpoint{centre_m};
  }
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

MovePlan Reference::move_plan() const noexcept {
  MoveLimits l = limits;
  if (shape == Shape::kStep) l.acceleration_m_s2 = 0.0;
  if (shape != Shape::kSCurve) l.jerk_m_s3 = 0.0;
  return plan_move(std::fabs(target_m - centre_m), l);
}
// [rt-end]

double Reference::period_s() const noexcept {
  if (shape == Shape::kChirp) return 1.0 / end_frequency_hz;
  if (shape == Shape::kProfile) return profile != nullptr ? profile->duration_s() : 0.0;
  if (shape == Shape::kMultiSine) {
    double slowest = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < std::min(sines, kMaxSines); ++i) slowest = std::min(slowest, frequencies_hz[i]);
    return 1.0 / slowest;
  }
  return 1.0 / frequency_hz;
}

double Reference::scale_m() const noexcept {
  if (is_move()) return std::fabs(target_m - centre_m);
  if (shape == Shape::kProfile) return 0.5 * (highest_m() - lowest_m());
  if (shape != Shape::kMultiSine) return amplitude_m;
  double sum = 0.0;
  for (std::size_t i = 0; i < std::min(sines, kMaxSines); ++i) sum += std::fabs(amplitudes_m[i]);
  return sum;
}

double Reference::lowest_m() const noexcept {
  if (shape == Shape::kProfile) return profile != nullptr ? profile->lowest_m() : centre_m;
  return is_move() ? std::min(centre_m, target_m) : centre_m - scale_m();
}

double Reference::highest_m() const noexcept {
  if (shape == Shape::kProfile) return profile != nullptr ? profile->highest_m() : centre_m;
  return is_move() ? std::max(centre_m, target_m) : centre_m + scale_m();
}

double Reference::peak_speed_m_s() const noexcept {
  switch (shape) {
    case Shape::kSine: return kTwoPi * frequency_hz * amplitude_m;
    case Shape::kTriangle: return 4.0 * amplitude_m * frequency_hz;
    case Shape::kChirp: return kTwoPi * std::max(frequency_hz, end_frequency_hz) * amplitude_m;
    case Shape::kMultiSine: {
      double sum = 0.0;
      for (std::size_t i = 0; i < std::min(sines, kMaxSines); ++i) {
        sum += kTwoPi * std::fabs(frequencies_hz[i] * amplitudes_m[i]);
      }
      return sum;
    }
    case Shape::kProfile: return profile != nullptr ? profile->peak_speed_m_s() : 0.0;
    default: break;
  }
  const MovePlan p = move_plan();
  if (p.distance_m > 0.0 && p.peak_velocity_m_s <= 0.0) return std::numeric_limits<double>::infinity();
  return p.peak_velocity_m_s;
}

const char* shape_name(Reference::Shape s) noexcept {
  switch (s) {
    case Reference::Shape::kSine: return "sine";
    case Reference::Shape::kTriangle: return "triangle";
    case Reference::Shape::kStep: return "step";
    case Reference::Shape::kTrapezoid: return "trapezoid";
    case Reference::Shape::kSCurve: return "s-curve";
    case Reference::Shape::kMultiSine: return "multi-sine";
    case Reference::Shape::kChirp: return "chirp";
    case Reference::Shape::kProfile: return "profile";
  }
  return "?";
}

}  // namespace ehlc::control
