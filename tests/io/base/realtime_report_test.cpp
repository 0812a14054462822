// The real-time report's text (io/base/realtime_report.h), as every command prints it, and its
// refusal, which names every refused setting.
#include "ehlc/io/base/realtime_report.h"

#include <gtest/gtest.h>

#include <sstream>
#include <string>

namespace ehlc::io {
namespace {

TEST(RealtimeReport, EachSettingIsALineAppliedOrNot) {
  rt::RealtimeReport r;
  r.applied = {"fast thread: SCHED_FIFO priority 80"};
  r.not_applied = {"process: mlockall: Operation not permitted"};
  std::ostringstream out;
  print_realtime_report(r, out);
  EXPECT_EQ(out.str(),
            "rt          applied: fast thread: SCHED_FIFO priority 80\n"
            "rt          NOT applied: process: mlockall: Operation not permitted\n");
}

TEST(RealtimeReport, ARefusalNamesEveryRefusedSettingAndNothingIsRefusedWhenAllApplied) {
  rt::RealtimeReport r;
  r.applied = {"a"};
  EXPECT_NO_THROW(refuse_unless_applied(r, "required,"));
  r.not_applied = {"b: no", "c: no"};
  try {
    refuse_unless_applied(r, "required,");
    FAIL() << "not refused";
  } catch (const rt::RealtimeRefused& e) {
    EXPECT_EQ(std::string(e.what()), "required, refused: b: no; c: no;");
  }
}

}  // namespace
}  // namespace ehlc::io
