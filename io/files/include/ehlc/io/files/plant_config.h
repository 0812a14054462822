// Reading actuator parameter files (scenarios/plant/*.toml) into the simulator's parameters,
// with every key required, range-checked and named in errors; unknown keys are refused.
#pragma once

#include <cstdint>
#include <string>

#include "ehlc/control/reference.h"
#include "ehlc/io/base/config.h"
#include "ehlc/plant/actuator.h"

namespace ehlc::io {

struct PlantConfig {
  plant::ActuatorParams params;
  plant::ActuatorDrift drift;
  plant::SensorNoise noise;
  /// The simulated sensors' noise stream (a scenario's [plant] seed; Actuator's default 1).
  std::uint64_t noise_seed = 1;
};

/// Reads the plant tables of `root` (motor, pump, ..., drift); checks physical consistency by
/// constructing an Actuator. Throws ConfigError naming the file and key.
PlantConfig read_plant(const ConfigTable& root);

/// Loads a plant file, or the embedded default (scenarios/plant/lab-rig.toml) when path is empty.
PlantConfig load_plant(const std::string& path);

// The cross-checks of a run against its plant, before it runs: the file's values are checked
// by read_plant, but a run changes them (its load, the drift), and its reference must fit.

/// The simulator's own checks (Actuator's constructor: the substep against the hydraulic
/// resonance, which a lighter load or colder oil makes faster) on the parameters as a run uses
/// them; throws ConfigError "WHERE...: actuator parameter ..." naming the load and the drift.
void check_plant_as_run(const plant::ActuatorParams& params, const PlantConfig& rig, const std::string& where);

/// A reference whose range (centre_m +- amplitude_m, a move's start and target, a
/// multi-sine's centre +- the sum of its amplitudes) leaves the plant's stroke [0, stroke_m]:
/// throws ConfigError "WHERE: ... leaves the stroke [0, S] m".
void check_reference_in_stroke(const control::Reference& reference, const plant::ActuatorParams& params,
                               const std::string& where);

/// The piston's top speed, extending: the pump's full flow D omega_max into the cap side's
/// area (no leakage; retracting, into the smaller annulus, is faster).
[[nodiscard]] double top_piston_speed_m_s(const plant::ActuatorParams& params) noexcept;

/// The piston's top acceleration, extending: the motor's acceleration limit's flow rate
/// D alpha_max into the cap side (no compressibility: the oil's spring only delays it).
[[nodiscard]] double top_piston_acceleration_m_s2(const plant::ActuatorParams& params) noexcept;

/// check_reference_in_stroke, and for the references users send (not the paper's sine and
/// triangle, nor a step without a rate limit) a peak speed beyond top_piston_speed_m_s, and a
/// move's acceleration limit beyond top_piston_acceleration_m_s2: throws ConfigError "WHERE:
/// the reference asks for V m/s (KEY), more than ...".
void check_reference_feasible(const control::Reference& reference, const plant::ActuatorParams& params,
                              const std::string& where);

}  // namespace ehlc::io
