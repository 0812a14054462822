// The axis between runs (io/nodes/axis_session.h): a run starts only from disabled and only on an
// enable; nothing leaves faulted but a reset; no automatic restart in either mode.
#include "ehlc/io/nodes/axis_session.h"

#include <gtest/gtest.h>

namespace ehlc::io::axis_session_test {
namespace {

using rt::AxisState;
using rt::StopCause;

rt::StopReport ended(StopCause cause) {
  rt::StopReport r;
  r.cause = cause;
  r.final_state = rt::is_fault(cause) ? AxisState::kFaulted : AxisState::kDisabled;
  return r;
}

TEST(AxisSession, RequestModeStartsEachRunOnItsOwnEnable) {
  AxisSession s(EnableMode::kRequest);
  EXPECT_FALSE(s.enabled());
  EXPECT_TRUE(s.waits_for_requests());
  EXPECT_EQ(s.why_not_enabled(), "disabled: waiting for an enable (ehlc axis enable)");
  const RequestAnswer a = s.request(AxisRequest::kEnable);
  EXPECT_TRUE(a.accepted);
  EXPECT_EQ(a.from, AxisState::kDisabled);
  EXPECT_EQ(a.to, AxisState::kEnabling);
  EXPECT_TRUE(s.enabled());
  s.started();
  EXPECT_FALSE(s.enabled()) << "the enable is used by the run";
  EXPECT_EQ(s.state(), AxisState::kRunning);
  s.ended(ended(StopCause::kDone));
  EXPECT_EQ(s.state(), AxisState::kDisabled);
  EXPECT_FALSE(s.enabled()) << "the next run needs an enable of its own";
}

TEST(AxisSession, NothingLeavesFaultedButAResetAndAResetNeverEnables) {
  AxisSession s(EnableMode::kRequest);
  (void)s.request(AxisRequest::kEnable);
  s.started();
  s.ended(ended(StopCause::kSensorStale));
  EXPECT_EQ(s.state(), AxisState::kFaulted);
  EXPECT_FALSE(s.enabled());
  EXPECT_NE(s.why_not_enabled().find("faulted (sensor stale)"), std::string::npos) << s.why_not_enabled();

  const RequestAnswer refused = s.request(AxisRequest::kEnable);
  EXPECT_FALSE(refused.accepted);
  EXPECT_EQ(refused.to, AxisState::kFaulted);
  EXPECT_NE(refused.text.find("reset first"), std::string::npos) << refused.text;
  const RequestAnswer stop = s.request(AxisRequest::kStop);
  EXPECT_TRUE(stop.accepted);
  EXPECT_EQ(s.state(), AxisState::kFaulted) << "a stop does not clear a fault";

  const RequestAnswer reset = s.request(AxisRequest::kReset);
  EXPECT_TRUE(reset.accepted);
  EXPECT_EQ(reset.from, AxisState::kFaulted);
  EXPECT_EQ(reset.to, AxisState::kDisabled);
  EXPECT_NE(reset.text.find("sensor stale"), std::string::npos) << reset.text;
  EXPECT_FALSE(s.enabled()) << "a reset never enables";
  EXPECT_TRUE(s.request(AxisRequest::kEnable).accepted);
  EXPECT_TRUE(s.enabled());
}

TEST(AxisSession, AStopWithdrawsAPendingEnableAndAResetWhenDisabledChangesNothing) {
  AxisSession s(EnableMode::kRequest);
  const RequestAnswer reset = s.request(AxisRequest::kReset);
  EXPECT_TRUE(reset.accepted);
  EXPECT_EQ(reset.to, AxisState::kDisabled);
  EXPECT_FALSE(s.enabled());
  (void)s.request(AxisRequest::kEnable);
  EXPECT_TRUE(s.request(AxisRequest::kEnable).accepted) << "a second enable is the same enable";
  const RequestAnswer stop = s.request(AxisRequest::kStop);
  EXPECT_TRUE(stop.accepted);
  EXPECT_FALSE(s.enabled());
}

TEST(AxisSession, DuringARunOnlyAStopIsAccepted) {
  const RequestAnswer stop = AxisSession::request_during_run(AxisRequest::kStop, AxisState::kRunning);
  EXPECT_TRUE(stop.accepted);
  EXPECT_EQ(stop.to, AxisState::kStopping);
  for (const AxisRequest r : {AxisRequest::kEnable, AxisRequest::kReset}) {
    const RequestAnswer a = AxisSession::request_during_run(r, AxisState::kHolding);
    EXPECT_FALSE(a.accepted) << axis_request_name(r);
    EXPECT_NE(a.text.find("a run is under way (holding)"), std::string::npos) << a.text;
  }
}

TEST(AxisSession, AutoModeEnablesEachRunUntilATripOrAStopAndNeverAfter) {
  for (const StopCause end : {StopCause::kSoftLimit, StopCause::kPlantGone, StopCause::kRequested}) {
    SCOPED_TRACE(rt::stop_cause_name(end));
    AxisSession s(EnableMode::kAuto);
    EXPECT_FALSE(s.waits_for_requests());
    for (int run = 0; run < 3; ++run) {
      ASSERT_TRUE(s.enabled()) << "run " << run;
      s.started();
      s.ended(ended(StopCause::kDone));
    }
    s.started();
    s.ended(ended(end));
    EXPECT_FALSE(s.enabled());
    EXPECT_FALSE(s.request(AxisRequest::kEnable).accepted) << "auto mode takes no operator's enable";
    (void)s.request(AxisRequest::kReset);
    EXPECT_FALSE(s.enabled()) << "not after a reset either: no automatic restart";
  }
  AxisSession s(EnableMode::kAuto);
  EXPECT_TRUE(s.request(AxisRequest::kStop).accepted);
  EXPECT_FALSE(s.enabled()) << "a stop request between runs ends the session";
}

}  // namespace
}  // namespace ehlc::io::axis_session_test
