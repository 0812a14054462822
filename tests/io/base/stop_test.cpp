// The stop flag (io/base/stop.h): its first reason kept, the axis attached asked for its orderly
// stop by a request that comes before or during the attachment, and no axis once detached.
#include "ehlc/io/base/stop.h"

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <thread>
#include <vector>

namespace ehlc::io {
namespace {

TEST(StopFlag, TheFirstReasonIsKept) {
  StopFlag stop;
  EXPECT_FALSE(stop.requested());
  EXPECT_EQ(stop.why(), nullptr);
  stop.request("SIGTERM");
  stop.request("SIGINT");
  EXPECT_TRUE(stop.requested());
  EXPECT_EQ(std::string(stop.why()), "SIGTERM");
}

TEST(StopFlag, TheAttachedAxisIsAskedToStopWhetherTheRequestCameBeforeOrDuring) {
  StopFlag during;
  rt::AxisControl a;
  {
    const AttachedAxis attached(&during, a);
    EXPECT_FALSE(a.stop_requested());
    during.request("during");
    EXPECT_TRUE(a.stop_requested());
  }
  StopFlag before;
  before.request("before");
  rt::AxisControl b;
  const AttachedAxis attached(&before, b);
  EXPECT_TRUE(b.stop_requested());
}

TEST(StopFlag, ADetachedAxisIsLeftAlone) {
  StopFlag stop;
  rt::AxisControl axis;
  { const AttachedAxis attached(&stop, axis); }
  stop.request("after");
  EXPECT_FALSE(axis.stop_requested());
  const AttachedAxis none(nullptr, axis);  // no flag: nothing to attach to
  EXPECT_FALSE(axis.stop_requested());
}

TEST(StopFlag, EveryAxisAttachedAtOnceIsAskedAndEachDetachesItsOwn) {
  // Runs side by side (ehlc results, a stability scenario's cases): one request reaches all.
  StopFlag stop;
  rt::AxisControl a;
  rt::AxisControl b;
  rt::AxisControl c;
  const AttachedAxis first(&stop, a);
  {
    const AttachedAxis gone(&stop, c);  // ended before the request
  }
  const AttachedAxis second(&stop, b);
  stop.request("SIGINT");
  EXPECT_TRUE(a.stop_requested());
  EXPECT_TRUE(b.stop_requested());
  EXPECT_FALSE(c.stop_requested());
}

TEST(StopFlag, AsManyAxesAsItHoldsAreAskedFromAnotherThread) {
  StopFlag stop;
  std::vector<rt::AxisControl> axes(StopFlag::kAxes);
  std::vector<std::unique_ptr<AttachedAxis>> attached;
  for (rt::AxisControl& a : axes) attached.push_back(std::make_unique<AttachedAxis>(&stop, a));
  std::thread([&] { stop.request("SIGTERM"); }).join();
  std::size_t asked = 0;
  for (const rt::AxisControl& a : axes) asked += a.stop_requested() ? 1U : 0U;
  EXPECT_EQ(asked, StopFlag::kAxes);
}

}  // namespace
}  // namespace ehlc::io
