// What the fast thread hands on for every tick, to the learner and to telemetry: the tick, the
// model version it ran with, the command it wrote and the law's own record of the tick.
#pragma once

#include <cstdint>

#include "ehlc/control/law.h"
#include "ehlc/control/signals.h"
#include "ehlc/rt/safety.h"

namespace ehlc::rt {

/// The law's step (`command`, `sample`) is its base, so that the fast thread has the law
/// write it in place (fast_tick.h): copied from the law's result it was loaded wider than it
/// had been stored, a store-forwarding stall every tick.
template <typename Sample>
struct TickRecord : control::LawStep<Sample> {
  std::uint64_t tick = 0;
  std::uint64_t model_version = 0;        ///< the snapshot version active at this tick (0: the initial model)
  AxisState state = AxisState::kRunning;  ///< the axis's state after the tick (safety.h)
  std::uint32_t skipped_before = 0;       ///< kRealtime: ticks skipped just before this one (an overrun)
};

}  // namespace ehlc::rt
