#include "realtime_options.h"

#include <ostream>
#include <string>

#include "ehlc/io/base/realtime_report.h"

namespace ehlc::cli {

std::optional<rt::ProcessRealtimeResult> setup_realtime_process(bool enabled, bool require, std::ostream& out) {
  if (!enabled) return std::nullopt;
  rt::ProcessRealtimeResult r = rt::apply_realtime_to_process(rt::ProcessRealtimeConfig{});
  io::print_realtime_report(r.report, out);
  if (require) io::refuse_unless_applied(r.report, "real-time setup required (--require-rt),");
  return r;
}

}  // namespace ehlc::cli
