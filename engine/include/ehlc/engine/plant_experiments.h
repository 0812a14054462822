// Open- and closed-loop experiments on the simulated actuator, shared by the tests, the
// `ehlc plant` figures and the benchmarks: the static dead-zone from a slow speed ramp, and a
// P-regulated run with a sine reference (the paper's Fig. 6), recorded tick by tick.
#pragma once

#include <cstdint>
#include <vector>

#include "ehlc/engine/actuator.h"
#include "ehlc/engine/p_regulator.h"

namespace ehlc::engine {

/// Static dead-zone: the band of pump speed [lower, upper] in which the piston, at mid-stroke,
/// stays at rest, found with a slow ramp of the speed command. Without load the band holds
/// zero (lower < 0 < upper); when the weight beats the charge force and stiction, the piston
/// sinks with no flow and the whole band lies at positive speeds (the pump must turn forward
/// to hold the load).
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
/// moving once |v| exceeds `moving_m_s`.
DeadZone measure_dead_zone(const ActuatorParams& params, double ramp_rad_s2 = 1.0, double moving_m_s = 1.0e-4,
                           double settle_s = 2.0);

/// One tick of a recorded run.
struct TraceRow {
  double t_s;
  double y_ref_m;
  double y_m;
  double v_m_s;
  double omega_rad_s;
  double omega_ref_rad_s;
  double load_pressure_pa;
  double p1_pa;  ///< cap-side pressure (true state, not a sensor)
  double p2_pa;  ///< rod-side pressure (true state)
  double accumulator_pa;
  double temperature_c;
};

/// The position reference: a sine or a triangle wave about `centre_m`. Both start at the
/// centre, rising; the triangle has the sine's amplitude and period, with straight ramps.
struct Reference {
  enum class Shape : std::uint8_t { kSine, kTriangle };
  Shape shape = Shape::kSine;
  double centre_m = 0.125;
  double amplitude_m = 0.05;
  double frequency_hz = 0.1;
  [[nodiscard]] double at(double t_s) const noexcept;
  [[nodiscard]] double period_s() const noexcept { return 1.0 / frequency_hz; }
};
const char* shape_name(Reference::Shape s) noexcept;

/// The P regulator alone tracking a sine: the actuator starts at rest at the reference's
/// centre; one row per control period `period_s` for `duration_s`.
std::vector<TraceRow> run_p_sine(Actuator& plant, const PRegulator& regulator, const Reference& reference,
                                 double duration_s, double period_s = 1.0e-3);

/// Net loop integral |sum of v d omega| of the v x omega trajectory over rows with t >= from_s,
/// in m/s * rad/s: the area the characteristic's loops enclose, counted with their sense of
/// traversal (a figure-eight's lobes would cancel), so a measure of its hysteresis.
double hysteresis_area(const std::vector<TraceRow>& rows, double from_s);

}  // namespace ehlc::engine
