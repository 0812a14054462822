// Private to io/tools/src (the latency benchmark's pieces): our blocks, `ehlc control --rt`'s
// loop (the tick, the learner learning and a telemetry observer taking every record) against
// the simulated plant in this process; and what a block over DDS shares with them.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "ehlc/control/compensation.h"
#include "ehlc/control/reference.h"
#include "ehlc/fuzzy/rule_base.h"
#include "ehlc/io/base/stop.h"
#include "ehlc/io/files/plant_config.h"
#include "ehlc/io/files/records.h"
#include "ehlc/io/rig/local_rig.h"
#include "ehlc/io/tools/latency_bench.h"
#include "ehlc/rt/config.h"

namespace ehlc::io::latency_bench {

/// What both kinds of our blocks run, as `ehlc control` does: its law and empty compensator on
/// the embedded lab rig, tracking the default reference, at `rate_hz` for `ticks` ticks with
/// the learner learning a batch every 0.2 s whatever the rate.
struct OurSetup {
  OurSetup(std::int64_t rate_hz, std::uint64_t ticks);
  PlantConfig rig = load_plant("");
  rt::RuntimeConfig runtime;
  control::CompensationLaw law{control::CompensationConfig{}};
  fuzzy::RuleBase initial = default_compensator();
  control::Reference reference;
};

/// What every block of ours measures, from the runtime's result.
Block our_block(const CompensationResult& r, std::uint64_t ticks, const TrackingError& tracking);

/// One block of ours against the simulated plant in this process; nothing when a stop request
/// ended it. The fast thread's real-time settings go to `applied` (the first block's).
std::optional<Block> run_our_block(std::int64_t rate_hz, std::uint64_t ticks, StopFlag* stop,
                                   std::vector<std::string>& applied);

}  // namespace ehlc::io::latency_bench
