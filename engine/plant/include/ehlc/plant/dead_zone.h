// The pump's dead-zone as the simulated actuator shows it: the band of pump speed in which the
// piston, at mid-stroke, stays at rest, found with a slow open-loop ramp of the speed command.
#pragma once

#include "ehlc/plant/actuator.h"

namespace ehlc::plant {

/// Static dead-zone. Without load the band holds zero (lower < 0 < upper); when the weight
/// beats the charge force and stiction, the piston sinks with no flow and the whole band lies
/// at positive speeds (the pump must turn forward to hold the load).
struct DeadZone {
  double lower_rad_s = 0.0;  ///< below this the piston retracts
  double upper_rad_s = 0.0;  ///< above this the piston extends
  /// Whether a pump speed lies in the band.
  [[nodiscard]] bool contains(double omega_rad_s) const noexcept {
    return omega_rad_s >= lower_rad_s && omega_rad_s <= upper_rad_s;
  }
  /// Width on the extending side, measured from zero speed (>= 0).
  [[nodiscard]] double positive_rad_s() const noexcept { return upper_rad_s > 0.0 ? upper_rad_s : 0.0; }
  /// Width on the retracting side, measured from zero speed (>= 0).
  [[nodiscard]] double negative_rad_s() const noexcept { return lower_rad_s < 0.0 ? -lower_rad_s : 0.0; }
};

/// Ramps omega_ref at `ramp_rad_s2` from 0 after `settle_s` at rest; the piston counts as
/// moving once |v| exceeds `moving_m_s`. Throws std::invalid_argument for a ramp or threshold
/// that is not positive, or a negative settle time.
DeadZone measure_dead_zone(const ActuatorParams& params, double ramp_rad_s2 = 1.0, double moving_m_s = 1.0e-4,
                           double settle_s = 2.0);

}  // namespace ehlc::plant
