// What a run of the runtime returns and where its records go (runtime.h).
#pragma once

#include <cstdint>
#include <functional>
#include <utility>

#include "ehlc/rt/loop_stats.h"
#include "ehlc/rt/realtime_setup.h"
#include "ehlc/rt/record.h"

namespace ehlc::rt {

template <typename Model>
struct RunResult {
  explicit RunResult(Model model) : final_model(std::move(model)) {}
  std::uint64_t command_hash = 0;  ///< CommandHash of every tick's command (command_hash.h)
  LoopStats stats;
  std::uint64_t snapshots_published = 0;
  std::uint64_t snapshots_rejected = 0;  ///< batches the law refused, or with a dropped sample
  std::uint64_t publish_timeouts = 0;
  std::uint64_t learner_ring_overflows = 0;
  std::uint64_t telemetry_ring_overflows = 0;
  Model final_model;  ///< the learner's model at the end
  RealtimeReport realtime;
};

/// Called on the slow side with every tick's record (telemetry, recording); may be empty.
template <typename Sample>
using RecordSink = std::function<void(const TickRecord<Sample>&)>;

}  // namespace ehlc::rt
