// The service's own per-tick code on the fast thread (io/service/local_axis.h: the scripted
// plant, the moving setpoints; the supervisor's stop at a tick and its heartbeat) under the
// allocation and lock counter, in a real-time segment of a service run in process.
#include <gtest/gtest.h>

#include <optional>
#include <sstream>

#include "../support/alloc_guard.h"
#include "ehlc/io/experiments/scenario.h"
#include "ehlc/io/service/local_axis.h"
#include "ehlc/io/service/served_run.h"
#include "ehlc/io/service/service.h"

namespace ehlc::io::service {
namespace {

// Counts the fast thread's heap calls and locks from its tick 1 to `last_tick`.
class ServiceCountingPlant final : public rt::PlantIo {
 public:
  ServiceCountingPlant(rt::PlantIo& inner, std::uint64_t last_tick) : inner_(inner), last_(last_tick) {}
  bool read_from_rt(std::uint64_t tick, control::SensorFrame& out) noexcept override {
    if (tick >= 1 && !started_) {  // tick 0 may still be setting up the thread
      guard_.emplace();
      started_ = true;
    }
    return inner_.read_from_rt(tick, out);
  }
  void write_from_rt(std::uint64_t tick, const control::Command& command) noexcept override {
    inner_.write_from_rt(tick, command);
    if (tick >= last_ && guard_) {
      heap_calls = guard_->calls();
      lock_calls = guard_->lock_calls();
      guard_.reset();
    }
  }
  std::size_t heap_calls = 999;
  std::size_t lock_calls = 999;

 private:
  rt::PlantIo& inner_;
  std::uint64_t last_;
  bool started_ = false;
  std::optional<test::AllocationGuard> guard_;
};

TEST(ServiceFastThread, ASegmentsTicksMakeNoHeapCallAndTakeNoLock) {
  if (!test::AllocationGuard::available()) GTEST_SKIP() << "sanitizer builds replace the allocator";
  std::ostringstream training;
  ExperimentOptions quick;
  quick.time_scale = 0.1;
  const ServedScenario sc = served_scenario(load_scenario({}), "learning", quick, training);
  ServedRun run = sc.run;
  run.runtime.loop.mode = rt::Mode::kRealtime;
  run.runtime.schedule.learn_from_tick = 0;  // snapshots switch while the ticks are counted
  std::optional<ServiceCountingPlant> counting;
  constexpr std::uint64_t kStopAt = 2000;
  MovesConfig moves;
  moves.start_m = sc.start_m;
  LocalServiceAxis axis(sc.plant, moves, run.runtime.loop.period_ns,
                        {{OperatorStep::Kind::kEnable, 0}, {OperatorStep::Kind::kStop, kStopAt}},
                        [&](rt::PlantIo& plant) -> rt::PlantIo& { return counting.emplace(plant, kStopAt + 100); });
  ServiceOptions o;
  StopFlag stop;
  Liveness live;
  ServiceStatus status;
  std::ostringstream out;
  const ServiceReport r = run_service(run, axis, o, stop, live, status, out);
  ASSERT_EQ(r.segments.size(), 1U) << out.str();
  EXPECT_EQ(r.segments[0].stop.cause, rt::StopCause::kRequested);  // the stop at a tick, inside the counted span
  EXPECT_GT(r.segments[0].versions, 3U);                           // snapshots taken meanwhile
  ASSERT_TRUE(counting.has_value());
  EXPECT_EQ(counting->heap_calls, 0U);
  EXPECT_EQ(counting->lock_calls, 0U);
}

}  // namespace
}  // namespace ehlc::io::service
