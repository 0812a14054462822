// Reading actuator parameter files (scenarios/plant/*.toml) into the simulator's parameters,
// with every key required, range-checked and named in errors; unknown keys are refused.
#pragma once

#include <string>

#include "ehlc/io/config.h"
#include "ehlc/plant/actuator.h"

namespace ehlc::io {

struct PlantConfig {
  plant::ActuatorParams params;
  plant::ActuatorDrift drift;
  plant::SensorNoise noise;
};

/// Reads the plant tables of `root` (motor, pump, ..., drift); checks physical consistency by
/// constructing an Actuator. Throws ConfigError naming the file and key.
PlantConfig read_plant(const ConfigTable& root);

/// Loads a plant file, or the embedded default (scenarios/plant/lab-rig.toml) when path is empty.
PlantConfig load_plant(const std::string& path);

}  // namespace ehlc::io
