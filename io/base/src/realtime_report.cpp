// The real-time report's text (realtime_report.h).
#include "ehlc/io/base/realtime_report.h"

#include <ostream>

namespace ehlc::io {

void print_realtime_report(const rt::RealtimeReport& report, std::ostream& out) {
  for (const auto& a : report.applied) out << "rt          applied: " << a << "\n";
  for (const auto& n : report.not_applied) out << "rt          NOT applied: " << n << "\n";
  out << std::flush;
}

void refuse_unless_applied(const rt::RealtimeReport& report, const std::string& why) {
  if (report.not_applied.empty()) return;
  std::string what = why + " refused:";
  for (const auto& n : report.not_applied) what += " " + n + ";";
  throw rt::RealtimeRefused(what);
}

}  // namespace ehlc::io
