// The proportional position regulator of the paper's rig: omega_p = K_p (y_ref - y), limited
// to the motor's speed range. Alone it tracks with the asymmetric lag of Fig. 6; with a fuzzy
// compensator it forms the indirect compensation of eq. (7).
#pragma once

namespace ehlc::control {

struct PRegulator {
  double gain_rad_s_per_m = 5000.0;  ///< K_p: 50 rad/s (about 480 rpm) per 10 mm of error
  double limit_rad_s = 157.08;       ///< output saturation, the motor's speed limit

  // [rt-begin] the fast thread's regulator
  /// K_p (y_ref - y), limited to +-limit_rad_s. A NaN input gives a NaN output: callers check
  /// their inputs (CompensationLaw::frame_valid_from_rt).
  [[nodiscard]] double command(double y_ref_m, double y_m) const noexcept {
    const double u = gain_rad_s_per_m * (y_ref_m - y_m);
    return u > limit_rad_s ? limit_rad_s : (u < -limit_rad_s ? -limit_rad_s : u);
  }
  // [rt-end]
};

}  // namespace ehlc::control
