// What the tests against a plant node without a scenario share: that plant node serves any run
// on its plant (the embedded lab rig, or --params) from y = 0.125 m, seed 1, so a run is
// described by its name, length and place in the session; the controller's starting model; and
// the same run in process, for its command hash.
#pragma once

#include <cstdint>
#include <string>

#include "ehlc/io/dds/transport.h"
#include "ehlc/io/files/plant_config.h"
#include "ehlc/io/rig/compensation_runtime.h"
#include "ehlc/io/rig/simulated_plant.h"
#include "ehlc/rt/runtime.h"

namespace ehlc::test {

/// The description of run `index` of `count` of `ticks` at 1 kHz on `rig`.
inline io::dds::RunInfo node_run(const std::string& scenario, std::uint64_t ticks, const io::PlantConfig& rig,
                                 std::uint32_t index = 0, std::uint32_t count = 1) {
  io::dds::RunInfo d;
  d.scenario_name = scenario;
  d.run_name = "run";
  d.run_index = index;
  d.run_count = count;
  d.parameter_hash = io::dds::parameter_hash(rig.params, rig.drift, rig.noise);
  d.period_ns = 1'000'000;
  d.substep_s = rig.params.substep_s;
  d.ticks = ticks;
  d.initial_position_m = 0.125;
  return d;
}

/// A model with every rule null, `sets` fuzzy sets an input (the default compensator's grid).
inline fuzzy::RuleBase empty_compensator(std::size_t sets = 15) {
  return fuzzy::RuleBase(
      {fuzzy::Partition::uniform("y_ref", 0.0, 0.25, sets), fuzzy::Partition::uniform("v", -0.05, 0.05, sets),
       fuzzy::Partition::uniform("y", 0.0, 0.25, sets)},
      "omega");
}

/// The run in process against the plant node's actuator (seed 1) from y = 0.125 m.
inline io::CompensationResult in_process(const io::PlantConfig& rig, const control::CompensationLaw& law,
                                         const fuzzy::RuleBase& model, const rt::RuntimeConfig& c,
                                         const control::Reference& reference) {
  plant::Actuator actuator(rig.params, rig.drift, rig.noise, 1);
  actuator.reset(0.125);
  io::SimulatedPlant sim(actuator, 1e-3);
  io::ReferenceSetpoints setpoints(reference, c.loop.period_ns);
  return rt::run(sim, setpoints, law, model, c);
}

}  // namespace ehlc::test
