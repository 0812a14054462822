// The report of a real-time setup (rt/realtime_setup.h, rt/process_setup.h) as every command
// prints it, and its refusal: one text for `ehlc control --rt`, `ehlc run --rt`, the nodes and
// the latency benchmark.
#pragma once

#include <iosfwd>
#include <string>

#include "ehlc/rt/realtime_setup.h"

namespace ehlc::io {

/// The lines "rt          applied: ..." and "rt          NOT applied: ...", flushed: they come
/// before the first tick, and before an exit on a refusal.
void print_realtime_report(const rt::RealtimeReport& report, std::ostream& out);

/// Throws rt::RealtimeRefused "WHY refused: A; B;" when any setting of `report` was refused.
void refuse_unless_applied(const rt::RealtimeReport& report, const std::string& why);

}  // namespace ehlc::io
