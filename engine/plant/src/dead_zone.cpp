#include "ehlc/plant/dead_zone.h"

#include <stdexcept>

namespace ehlc::plant {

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

}  // namespace ehlc::plant
