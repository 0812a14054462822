// The service's own per-tick code on the fast thread (io/service/local_axis.h: the scripted
// plant, the moving setpoints; the supervisor's stop at a tick and its heartbeat) under the
// allocation and lock counter, in a real-time segment of a service run in process; and the DDS
// service's hold where it was enabled with its frame tap (io/service/hold.h), in a run of their own.
#include <gtest/gtest.h>

#include <optional>
#include <sstream>

#include "../support/alloc_guard.h"
#include "ehlc/io/experiments/scenario.h"
#include "ehlc/io/rig/simulated_plant.h"
#include "ehlc/io/service/hold.h"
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

// The DDS service's setpoint until one comes, the position where it was enabled (hold.h), fed
// by the tap on the plant link: the same count over a real-time run against the simulated plant.
TEST(ServiceFastThread, TheHoldWhereEnabledAndItsFrameTapMakeNoHeapCallAndTakeNoLock) {
  if (!test::AllocationGuard::available()) GTEST_SKIP() << "sanitizer builds replace the allocator";
  std::ostringstream training;
  ExperimentOptions quick;
  quick.time_scale = 0.1;
  const ServedScenario sc = served_scenario(load_scenario({}), "learning", quick, training);
  rt::RuntimeConfig config = sc.run.runtime;
  config.loop.mode = rt::Mode::kRealtime;
  config.loop.ticks = 2200;
  config.schedule.learn_from_tick = 0;
  plant::Actuator actuator(sc.plant.params, sc.plant.drift, sc.plant.noise, sc.plant.noise_seed);
  actuator.reset(sc.start_m);
  SimulatedPlant simulated(actuator, static_cast<double>(config.loop.period_ns) * 1e-9);
  HoldWhereEnabled hold(sc.start_m + 0.02);  // before the first frame: another position
  FrameTap tap(simulated, hold);
  ServiceCountingPlant counting(tap, 2000);
  const control::CompensationLaw law(sc.run.law);
  const CompensationResult r = rt::run(counting, hold, law, sc.run.model, config);
  EXPECT_EQ(r.stop.cause, rt::StopCause::kDone);
  EXPECT_GT(r.snapshots_published, 3U);  // snapshots taken meanwhile
  EXPECT_EQ(counting.heap_calls, 0U);
  EXPECT_EQ(counting.lock_calls, 0U);
  // It held the first frame's position (the piston at rest where it was put), not the one before.
  EXPECT_NEAR(hold.setpoint_from_rt(0).y_m, sc.start_m, 1e-3);
}

}  // namespace
}  // namespace ehlc::io::service
