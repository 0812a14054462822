#include "ehlc/training/closed_loop.h"

#include <cmath>

namespace ehlc::training {

using plant::Actuator;
using plant::SensorSample;

std::size_t p_sine_rows(double duration_s, double period_s) noexcept {
  return static_cast<std::size_t>(std::llround(duration_s / period_s));
}

std::vector<TraceRow> run_p_sine(Actuator& plant, const control::PRegulator& regulator,
                                 const control::Reference& reference, double duration_s, double period_s) {
  std::vector<TraceRow> rows;
  rows.reserve(p_sine_rows(duration_s, period_s));
  append_p_sine(plant, regulator, reference, duration_s, period_s, rows);
  return rows;
}

void append_p_sine(Actuator& plant, const control::PRegulator& regulator, const control::Reference& reference,
                   double duration_s, double period_s, std::vector<TraceRow>& rows) {
  plant.reset(reference.at(0.0));
  const std::size_t ticks = p_sine_rows(duration_s, period_s);
  for (std::size_t k = 0; k < ticks; ++k) {
    const double t = static_cast<double>(k) * period_s;
    const double y_ref = reference.at(t);
    const SensorSample s = plant.measure();
    const double command = regulator.command(y_ref, s.y_m);
    rows.push_back({t, y_ref, s.y_m, s.v_m_s, s.omega_rad_s, command, s.load_pressure_pa, plant.state()[Actuator::kP1],
                    plant.state()[Actuator::kP2], plant.accumulator_pa(), plant.temperature_c()});
    plant.step(command, period_s);
  }
}

double hysteresis_area(const std::vector<TraceRow>& rows, double from_s) {
  double area = 0.0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    if (rows[i - 1].t_s < from_s) continue;
    area += 0.5 * (rows[i].v_m_s + rows[i - 1].v_m_s) * (rows[i].omega_rad_s - rows[i - 1].omega_rad_s);
  }
  return std::abs(area);
}

}  // namespace ehlc::training
