// Closed-loop records of the simulated actuator under the P regulator (the paper's Fig. 6 and
// its training stage), tick by tick, shared by the training stage, the `ehlc plant` figures,
// the tests and the benchmarks.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "ehlc/control/p_regulator.h"
#include "ehlc/control/reference.h"
#include "ehlc/plant/actuator.h"

namespace ehlc::training {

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

/// The P regulator alone tracking a sine: the actuator starts at rest at the reference's
/// centre; one row per control period `period_s` for `duration_s`.
std::vector<TraceRow> run_p_sine(plant::Actuator& plant, const control::PRegulator& regulator,
                                 const control::Reference& reference, double duration_s, double period_s = 1.0e-3);
/// The same run's rows appended to `rows` (which the caller may have reserved for several runs).
void append_p_sine(plant::Actuator& plant, const control::PRegulator& regulator, const control::Reference& reference,
                   double duration_s, double period_s, std::vector<TraceRow>& rows);
/// How many rows such a run makes.
[[nodiscard]] std::size_t p_sine_rows(double duration_s, double period_s) noexcept;

/// Net loop integral |sum of v d omega| of the v x omega trajectory over rows with t >= from_s,
/// in m/s * rad/s: the area the characteristic's loops enclose, counted with their sense of
/// traversal (a figure-eight's lobes would cancel), so a measure of its hysteresis.
double hysteresis_area(const std::vector<TraceRow>& rows, double from_s);

}  // namespace ehlc::training
