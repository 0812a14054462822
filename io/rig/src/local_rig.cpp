// The default compensator and the local rig's set-up (local_rig.h).
#include "ehlc/io/rig/local_rig.h"

namespace ehlc::io {
namespace {

double period_s_of(std::int64_t period_ns) { return static_cast<double>(period_ns) * 1e-9; }

}  // namespace

fuzzy::RuleBase default_compensator(std::size_t sets) {
  return fuzzy::RuleBase(
      {fuzzy::Partition::uniform("y_ref", 0.0, 0.25, sets), fuzzy::Partition::uniform("v", -0.05, 0.05, sets),
       fuzzy::Partition::uniform("y", 0.0, 0.25, sets)},
      "omega");
}

LocalRig::LocalRig(const PlantConfig& config, const control::Reference& reference, std::int64_t period_ns,
                   std::optional<double> start_m)
    : actuator(config.params, config.drift, config.noise, config.noise_seed),
      plant(actuator, period_s_of(period_ns)),
      setpoints(reference, period_ns) {
  actuator.reset(start_m.value_or(reference.at(0.0)));
}

LocalRig::LocalRig(const plant::ActuatorParams& params, const control::Reference& reference, std::int64_t period_ns,
                   std::optional<double> start_m)
    : actuator(params), plant(actuator, period_s_of(period_ns)), setpoints(reference, period_ns) {
  actuator.reset(start_m.value_or(reference.at(0.0)));
}

}  // namespace ehlc::io
