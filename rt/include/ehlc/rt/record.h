// What the fast thread hands on for every tick, to the learner and to telemetry: the tick, the
// model version it ran with, the command it wrote and the law's own record of the tick.
#pragma once

#include <cstdint>

#include "ehlc/control/signals.h"
#include "ehlc/rt/safety.h"

namespace ehlc::rt {

template <typename Sample>
struct TickRecord {
  std::uint64_t tick = 0;
  std::uint64_t model_version = 0;  ///< the snapshot version active at this tick (0: the initial model)
  control::Command command;
  Sample sample{};
  AxisState state = AxisState::kRunning;  ///< the axis's state after the tick (safety.h)
  std::uint32_t skipped_before = 0;       ///< kRealtime: ticks skipped just before this one (an overrun)
};

}  // namespace ehlc::rt
