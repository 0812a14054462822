// Private to io/tools/src (the latency benchmark's pieces): our blocks over DDS (--dds), each
// against a fresh `ehlc plant-node --timing realtime` on CPU 0 at SCHED_FIFO 50, our
// controller node's side (its DDS I/O thread, Cyclone's threads, the telemetry topics) beside
// the fast thread.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "ehlc/io/tools/latency_bench.h"

namespace ehlc::io::latency_bench {

/// The plant node's placement: util-linux's chrt and taskset.
inline constexpr const char* kChrt = "chrt";
inline constexpr const char* kTaskset = "taskset";

/// What the blocks over DDS run against, for the settings and the plan.
std::string dds_text();

/// One block of ours against a fresh plant node over DDS, the controller's output in a log;
/// nothing when a stop request ended it. Throws std::runtime_error, quoting both logs, when the
/// plant node fails or the link does.
std::optional<Block> run_our_block_over_dds(const Options& o, std::int64_t rate_hz, std::uint64_t ticks, double seconds,
                                            std::size_t index, const std::filesystem::path& work,
                                            std::vector<std::string>& applied);

}  // namespace ehlc::io::latency_bench
