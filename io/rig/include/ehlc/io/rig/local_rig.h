// The local rig, set up in one place for every run against it in this process (`ehlc control`,
// the latency benchmark's blocks, the runtime's tests and benchmarks): the default compensator,
// the simulated actuator behind the runtime's plant and setpoint boundaries, and the tracking
// error taken from the records.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>

#include "ehlc/control/reference.h"
#include "ehlc/fuzzy/rule_base.h"
#include "ehlc/io/files/plant_config.h"
#include "ehlc/io/files/records.h"
#include "ehlc/io/rig/simulated_plant.h"
#include "ehlc/plant/actuator.h"
#include "ehlc/rt/safety.h"

namespace ehlc::io {

/// `ehlc control`'s compensator h*(y_ref, v, y) -> omega on the rig's ranges (y_ref and y over
/// [0, 0.25] m, v over [-0.05, 0.05] m/s), `sets` fuzzy sets an input, every rule null: all it
/// knows it learns.
[[nodiscard]] fuzzy::RuleBase default_compensator(std::size_t sets = 15);

/// The simulated actuator behind the runtime's plant boundary and a reference behind its
/// setpoint boundary, both at one period; the piston at rest where the reference starts, or at
/// `start_m`. Neither copied nor moved: the plant holds the actuator.
struct LocalRig {
  /// The plant file's actuator: its parameters, drift and sensor noise (config.noise_seed).
  LocalRig(const PlantConfig& config, const control::Reference& reference, std::int64_t period_ns,
           std::optional<double> start_m = std::nullopt);
  /// An actuator of `params`, without drift or sensor noise.
  LocalRig(const plant::ActuatorParams& params, const control::Reference& reference, std::int64_t period_ns,
           std::optional<double> start_m = std::nullopt);
  LocalRig(const LocalRig&) = delete;
  LocalRig& operator=(const LocalRig&) = delete;
  LocalRig(LocalRig&&) = delete;
  LocalRig& operator=(LocalRig&&) = delete;
  ~LocalRig() = default;

  plant::Actuator actuator;
  SimulatedPlant plant;
  ReferenceSetpoints setpoints;
};

/// The RMS tracking error y_ref - y over the records of the ticks in [from, to) while the axis
/// ran (not the safe stop after the run), fed by the runtime's record sink (its telemetry
/// thread).
class TrackingError {
 public:
  /// Every tick's record.
  TrackingError() = default;
  TrackingError(std::uint64_t from, std::uint64_t to) noexcept : from_(from), to_(to) {}

  void add_from_telemetry(const CompensationRecord& rec) noexcept {
    ++records_;
    if (rec.tick < from_ || rec.tick >= to_ || rec.state != rt::AxisState::kRunning) return;
    const double e = rec.sample.y_ref_m - rec.sample.y_m;
    sum_sq_ += e * e;
    ++counted_;
  }
  /// Every record taken, counted or not.
  [[nodiscard]] std::uint64_t records() const noexcept { return records_; }
  /// The records the error is over.
  [[nodiscard]] std::uint64_t counted() const noexcept { return counted_; }
  /// 0 when no record counted.
  [[nodiscard]] double rms_m() const noexcept {
    return counted_ == 0 ? 0.0 : std::sqrt(sum_sq_ / static_cast<double>(counted_));
  }

 private:
  std::uint64_t from_ = 0;
  std::uint64_t to_ = std::numeric_limits<std::uint64_t>::max();
  std::uint64_t records_ = 0;
  std::uint64_t counted_ = 0;
  double sum_sq_ = 0.0;
};

}  // namespace ehlc::io
