// What the tests against a plant node without a scenario share: that plant node serves any run
// on its plant (the embedded lab rig, or --params) from y = 0.125 m, seed 1, so a run is
// described by its name, length and place in the session; and the same run in process, for its
// command hash. The controller's starting model is io::default_compensator (local_rig.h).
#pragma once

#include <cstdint>
#include <string>

#include "ehlc/io/dds/transport.h"
#include "ehlc/io/files/plant_config.h"
#include "ehlc/io/rig/compensation_runtime.h"
#include "ehlc/io/rig/local_rig.h"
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

/// The run in process against the plant node's actuator (seed 1) from y = 0.125 m.
inline io::CompensationResult in_process(const io::PlantConfig& rig, const control::CompensationLaw& law,
                                         const fuzzy::RuleBase& model, const rt::RuntimeConfig& c,
                                         const control::Reference& reference) {
  io::LocalRig local(rig, reference, c.loop.period_ns, 0.125);
  return rt::run(local.plant, local.setpoints, law, model, c);
}

}  // namespace ehlc::test
