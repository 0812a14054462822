#include "ehlc/engine/plant_experiments.h"

#include <cmath>
#include <numbers>

namespace ehlc::engine {

DeadZone measure_dead_zone(const ActuatorParams& params, double ramp_rad_s2, double moving_m_s, double settle_s) {
  DeadZone dz;
  constexpr double kPeriod = 1.0e-3;
  for (const double direction : {1.0, -1.0}) {
    Actuator plant(params);
    plant.reset(params.stroke_m / 2.0);
    double width = -1.0;
    for (double t = 0.0; t < settle_s; t += kPeriod) {
      plant.step(0.0, kPeriod);
      if (plant.state()[Actuator::kV] * direction > moving_m_s) width = 0.0;  // moves with no flow
    }
    const double limit = params.max_speed_rad_s;
    for (double t = 0.0; width < 0.0 && ramp_rad_s2 * t < limit; t += kPeriod) {
      plant.step(direction * ramp_rad_s2 * t, kPeriod);
      if (plant.state()[Actuator::kV] * direction > moving_m_s) width = std::abs(plant.state()[Actuator::kOmega]);
    }
    (direction > 0 ? dz.positive_rad_s : dz.negative_rad_s) = width < 0.0 ? limit : width;
  }
  return dz;
}

double SineReference::at(double t_s) const noexcept {
  return centre_m + amplitude_m * std::sin(2.0 * std::numbers::pi * frequency_hz * t_s);
}

std::vector<TraceRow> run_p_sine(Actuator& plant, const PRegulator& regulator, const SineReference& reference,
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
    rows.push_back({t, y_ref, s.y_m, s.v_m_s, s.omega_rad_s, command, s.load_pressure_pa, plant.accumulator_pa(),
                    plant.temperature_c()});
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
