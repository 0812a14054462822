// Private to io/tools/src (the latency benchmark's pieces): the peer, cyclictest (rt-tests),
// with our fast thread's settings, its results read from its JSON.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>

#include "ehlc/io/base/stop.h"
#include "ehlc/io/tools/latency_bench.h"

namespace ehlc::io::latency_bench {

inline constexpr const char* kPeerProgram = "cyclictest";

/// One block of cyclictest's, `loops` wake-ups at `rate_hz`, its files in `work`; nothing when
/// a stop request ended it. Throws std::runtime_error when cyclictest fails or measured elsewhere.
std::optional<Block> run_peer_block(std::int64_t rate_hz, std::uint64_t loops, double seconds,
                                    const std::filesystem::path& work, StopFlag* stop);

}  // namespace ehlc::io::latency_bench
