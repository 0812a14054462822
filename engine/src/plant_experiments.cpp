#include "ehlc/engine/plant_experiments.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace ehlc::engine {

DeadZone measure_dead_zone(const ActuatorParams& params, double ramp_rad_s2, double moving_m_s, double settle_s) {
  if (!(ramp_rad_s2 > 0.0) || !(moving_m_s > 0.0) || !(settle_s >= 0.0)) {
    throw std::invalid_argument("measure_dead_zone: ramp and speed threshold must be > 0, settle time >= 0");
  }
  constexpr double kPeriod = 1.0e-3;
  const double limit = params.max_speed_rad_s;
  DeadZone dz{-limit, limit};
  // Upward ramp: where a sinking piston comes to rest (the band's lower edge, when the load
  // sinks with no flow), then where it starts to extend (the upper edge).
  {
    Actuator plant(params);
    plant.reset(params.stroke_m / 2.0);
    for (double t = 0.0; t < settle_s; t += kPeriod) plant.step(0.0, kPeriod);
    // A sinking piston creeps by stick-slip, so sinking is judged on the mean speed over
    // windows of 0.2 s, not on the instantaneous speed.
    constexpr int kWindow = 200;
    const double x_settle = plant.state()[Actuator::kX];
    for (int k = 0; k < kWindow; ++k) plant.step(0.0, kPeriod);
    const bool sinking = (plant.state()[Actuator::kX] - x_settle) / (kWindow * kPeriod) < -moving_m_s;
    bool held = !sinking;
    double window_start_x = plant.state()[Actuator::kX];
    int tick = 0;
    for (double t = 0.0; ramp_rad_s2 * t < limit; t += kPeriod, ++tick) {
      plant.step(ramp_rad_s2 * t, kPeriod);
      const double v = plant.state()[Actuator::kV];
      if (!held && tick % kWindow == kWindow - 1) {
        const double mean_v = (plant.state()[Actuator::kX] - window_start_x) / (kWindow * kPeriod);
        window_start_x = plant.state()[Actuator::kX];
        if (mean_v > -moving_m_s) {
          held = true;
          dz.lower_rad_s = plant.state()[Actuator::kOmega];
        }
      }
      if (v > moving_m_s) {
        dz.upper_rad_s = plant.state()[Actuator::kOmega];
        break;
      }
    }
    if (!sinking) {
      // Downward ramp from rest: where the piston starts to retract.
      Actuator down(params);
      down.reset(params.stroke_m / 2.0);
      for (double t = 0.0; t < settle_s; t += kPeriod) down.step(0.0, kPeriod);
      for (double t = 0.0; ramp_rad_s2 * t < limit; t += kPeriod) {
        down.step(-ramp_rad_s2 * t, kPeriod);
        if (down.state()[Actuator::kV] < -moving_m_s) {
          dz.lower_rad_s = down.state()[Actuator::kOmega];
          break;
        }
      }
    }
  }
  return dz;
}

double Reference::at(double t_s) const noexcept {
  if (shape == Shape::kSine) return centre_m + amplitude_m * std::sin(2.0 * std::numbers::pi * frequency_hz * t_s);
  // Phase in [0, 1) from the rising zero crossing: up for the first quarter, down for half,
  // up again for the last quarter.
  const double cycles = frequency_hz * t_s;
  const double phase = cycles - std::floor(cycles);
  const double unit = phase < 0.25 ? 4.0 * phase : (phase < 0.75 ? 2.0 - 4.0 * phase : 4.0 * phase - 4.0);
  return centre_m + amplitude_m * unit;
}

const char* shape_name(Reference::Shape s) noexcept { return s == Reference::Shape::kSine ? "sine" : "triangle"; }

std::vector<TraceRow> run_p_sine(Actuator& plant, const PRegulator& regulator, const Reference& reference,
                                 double duration_s, double period_s) {
  plant.reset(reference.at(0.0));
  const auto ticks = static_cast<std::size_t>(std::llround(duration_s / period_s));
  std::vector<TraceRow> rows;
  rows.reserve(ticks);
  for (std::size_t k = 0; k < ticks; ++k) {
    const double t = static_cast<double>(k) * period_s;
    const double y_ref = reference.at(t);
    const SensorSample s = plant.measure();
    const double command = regulator.command(y_ref, s.y_m);
    rows.push_back({t, y_ref, s.y_m, s.v_m_s, s.omega_rad_s, command, s.load_pressure_pa, plant.state()[Actuator::kP1],
                    plant.state()[Actuator::kP2], plant.accumulator_pa(), plant.temperature_c()});
    plant.step(command, period_s);
  }
  return rows;
}

double hysteresis_area(const std::vector<TraceRow>& rows, double from_s) {
  double area = 0.0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    if (rows[i - 1].t_s < from_s) continue;
    area += 0.5 * (rows[i].v_m_s + rows[i - 1].v_m_s) * (rows[i].omega_rad_s - rows[i - 1].omega_rad_s);
  }
  return std::abs(area);
}

}  // namespace ehlc::engine
