// `--rt` and `--require-rt` of `ehlc control` and `ehlc run`: the process-wide real-time setup
// (rt/process_setup.h), applied first in the command, before any thread (the signal thread,
// ours, Cyclone DDS's) exists, and reported at once, before the first tick.
#pragma once

#include <iosfwd>
#include <optional>

#include "ehlc/rt/process_setup.h"

namespace ehlc::cli {

/// Exit code of a required real-time setting that was refused (main.cpp).
inline constexpr int kExitRealtimeRefused = 7;

/// With `enabled`, applies the process setup and prints its report to `out`; with `require`,
/// any refused item throws rt::RealtimeRefused naming it (nothing has been commanded yet).
/// Keep the result for the command's life: it holds /dev/cpu_dma_latency open.
std::optional<rt::ProcessRealtimeResult> setup_realtime_process(bool enabled, bool require, std::ostream& out);

}  // namespace ehlc::cli
