#include "realtime_options.h"

#include <ostream>
#include <string>

#include "ehlc/io/control_driver.h"

namespace ehlc::cli {

std::optional<rt::ProcessRealtimeResult> setup_realtime_process(bool enabled, bool require, std::ostream& out) {
  if (!enabled) return std::nullopt;
  rt::ProcessRealtimeResult r = rt::apply_realtime_to_process(rt::ProcessRealtimeConfig{});
  io::print_realtime_report(r.report, out);
  out << std::flush;  // before the first tick, and before an exit on a refusal
  if (require && !r.report.not_applied.empty()) {
    std::string what = "real-time setup required (--require-rt), refused:";
    for (const auto& n : r.report.not_applied) what += " " + n + ";";
    throw rt::RealtimeRefused(what);
  }
  return r;
}

}  // namespace ehlc::cli
