// The fast thread against a real plant: `ehlc plant-node --timing realtime` as its own process,
// the controller node's real-time loop with its DDS I/O thread, snapshots switching. From the
// first tick's wake-up to the last tick's command, the fast thread makes no heap call and
// takes no lock (the allocation guard counts them on that thread only): every dds_* call is
// the I/O thread's.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../../support/alloc_guard.h"
#include "ehlc/io/files/plant_config.h"
#include "ehlc/io/nodes/controller_node.h"
#include "ehlc/io/rig/simulated_plant.h"
#include "ehlc/rt/runtime.h"
#include "node_run.h"
#include "plant_process.h"

namespace ehlc::io::dds {
namespace {

using test::PlantProcess;

// Counts on the fast thread from tick 1 (tick 0 may still be setting the thread up) to the
// last command of the safe stop after the run's last tick (the valve at zero speed).
class CountingBoundary final : public rt::PlantIo {
 public:
  CountingBoundary(rt::PlantIo& inner, std::uint64_t last_tick) : inner_(inner), last_(last_tick) {}
  bool read_from_rt(std::uint64_t tick, control::SensorFrame& out) noexcept override {
    if (tick >= 1 && !guard_ && !counted) guard_.emplace();  // tick 1 may have been skipped (an overrun)
    return inner_.read_from_rt(tick, out);
  }
  void write_from_rt(std::uint64_t tick, const control::Command& command) noexcept override {
    inner_.write_from_rt(tick, command);
    const bool final_command = command.mode == control::CommandMode::kBrake && command.omega_ref_rad_s == 0.0;
    if (tick >= last_ && final_command && guard_) {
      heap_calls = guard_->calls();
      lock_calls = guard_->lock_calls();
      counted = true;
      guard_.reset();
    }
  }
  [[nodiscard]] bool ended_from_rt() const noexcept override { return inner_.ended_from_rt(); }
  std::int64_t wait_from_rt(std::uint64_t tick, std::int64_t deadline_ns) noexcept override {
    return inner_.wait_from_rt(tick, deadline_ns);
  }
  std::size_t heap_calls = 0;
  std::size_t lock_calls = 0;
  bool counted = false;

 private:
  rt::PlantIo& inner_;
  std::uint64_t last_;
  std::optional<test::AllocationGuard> guard_;
};

TEST(DdsFastThread, TheRealTimeLoopAgainstAPlantNodeMakesNoHeapCallAndTakesNoLock) {
  if (!test::AllocationGuard::available()) GTEST_SKIP() << "sanitizer builds replace the allocator";
  constexpr std::uint64_t kTicks = 12000;
  PlantProcess plant(std::to_string(EHLC_TEST_DDS_DOMAIN));
  StopFlag stop;
  NodeOptions o;
  o.domain = EHLC_TEST_DDS_DOMAIN;
  o.timing = LinkTiming::kRealtime;
  o.max_seconds = 50;
  Controller controller(o, stop);

  // The plant node without a scenario serves any run on the embedded lab rig from y = 0.125 m.
  const PlantConfig rig = load_plant("");
  const RunInfo d = test::node_run("fast-thread-test", kTicks, rig);
  rt::RuntimeConfig c;
  c.loop.mode = rt::Mode::kRealtime;
  c.loop.ticks = kTicks;
  // A loaded 2-core VM without real-time scheduling overruns ticks in a row, and stalls a process
  // for tens of ms now and then: not what this tests. The sensor timeout at twice the default
  // (0.5 s until issue 30, whose polling I/O thread held the plant's states back for 100 ms).
  c.safety.overruns_trip = 100'000;
  c.safety.sensor_timeout_s = 0.1;
  const control::CompensationLaw law{control::CompensationConfig{}};
  const fuzzy::RuleBase model = io::default_compensator();
  const control::Reference reference;
  ReferenceSetpoints setpoints(reference, c.loop.period_ns);
  std::optional<CountingBoundary> counting;
  std::ostringstream out;
  const CompensationResult r = controller.run(
      d, law, model, c, setpoints, [](const CompensationRecord&) {}, out,
      [&](rt::PlantIo& link) -> rt::PlantIo& { return counting.emplace(link, kTicks - 1); });

  ASSERT_FALSE(r.ended_early) << out.str();
  ASSERT_TRUE(counting && counting->counted);
  EXPECT_GT(r.stats.snapshots_applied, 20U);  // snapshots switched during the measured ticks
  // The commands did go out, one per tick run (a loaded VM skips ticks after an overrun).
  EXPECT_GT(controller.last_report().pump.commands + r.stats.skipped_ticks, kTicks - 10);
  EXPECT_EQ(counting->heap_calls, 0U);
  EXPECT_EQ(counting->lock_calls, 0U);
}

// A run that follows the setpoint topic: a writer in this process (its own participant) asks
// for y = 0.16 m while the scenario's reference would have the piston at 0.125 m; the controller
// follows it and the piston gets there.
TEST(DdsSetpointTopic, TheControllerFollowsTheSetpointTopic) {
  constexpr std::uint64_t kTicks = 3000;
  PlantProcess plant(std::to_string(EHLC_TEST_DDS_DOMAIN_SETPOINT));
  StopFlag stop;
  NodeOptions o;
  o.domain = EHLC_TEST_DDS_DOMAIN_SETPOINT;
  o.timing = LinkTiming::kRealtime;
  o.max_seconds = 50;
  o.setpoint_topic = true;
  Controller controller(o, stop);

  const Participant other(EHLC_TEST_DDS_DOMAIN_SETPOINT);
  const Topics topics(other.get());
  Writer<ehlc_Setpoint> writer = make_writer<ehlc_Setpoint>(topics, topics.setpoint, "ehlc_setpoint");
  std::atomic<bool> done{false};
  std::thread publisher([&] {
    for (std::uint64_t n = 0; !done.load(std::memory_order_acquire); ++n) {
      ehlc_Setpoint sp{};
      sp.actuator_id = 1;
      sp.sequence_number = n;
      sp.position_m = 0.16;
      writer.write(sp);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
  struct Joiner {  // the publisher ends with the test, whichever way it ends
    std::atomic<bool>& done;
    std::thread& t;
    ~Joiner() {
      done.store(true, std::memory_order_release);
      t.join();
    }
  } joiner{done, publisher};

  const PlantConfig rig = load_plant("");
  const RunInfo d = test::node_run("setpoint-topic-test", kTicks, rig);
  rt::RuntimeConfig c;
  c.loop.mode = rt::Mode::kRealtime;
  c.loop.ticks = kTicks;
  // A loaded 2-core VM without real-time scheduling overruns ticks in a row, and stalls a process
  // for tens of ms now and then: not what this tests. The sensor timeout at twice the default
  // (0.5 s until issue 30, whose polling I/O thread held the plant's states back for 100 ms).
  c.safety.overruns_trip = 100'000;
  c.safety.sensor_timeout_s = 0.1;
  control::CompensationConfig law_config;
  law_config.topology = control::Topology::kPOnly;  // the regulator alone: what is followed is the point
  const control::CompensationLaw law{law_config};
  const fuzzy::RuleBase model = io::default_compensator(3);
  const control::Reference reference;
  ReferenceSetpoints scenario_reference(reference, c.loop.period_ns);
  std::vector<CompensationRecord> last;
  std::ostringstream out;
  const CompensationResult r = controller.run(
      d, law, model, c, scenario_reference,
      [&](const CompensationRecord& rec) {
        if (rec.tick >= kTicks - 200 && rec.tick < kTicks) last.push_back(rec);  // not the safe stop after
      },
      out);

  ASSERT_FALSE(r.ended_early) << out.str();
  ASSERT_FALSE(last.empty());
  for (const CompensationRecord& rec : last) EXPECT_EQ(rec.sample.y_ref_m, 0.16);
  EXPECT_NEAR(last.back().sample.y_m, 0.16, 0.005);  // 35 mm away at the start
}

// A second writer of commands for the axis, its own participant, writes a wild command for
// every state the plant publishes (its sequence number, so that a stepped plant would take it
// as the answer) all through a stepped run. The plant node binds to the controller that wrote
// the run's description and rejects the other writer, saying so once: the run's commands are
// exactly the in-process lockstep run's (its command hash), not one of the intruder's applied.
TEST(DdsIntruder, ASecondCommandWriterIsRejectedAndTheRunIsTheInProcessOne) {
  constexpr std::uint64_t kTicks = 2000;
  const std::string log = ::testing::TempDir() + "intruder-plant.log";
  PlantProcess plant(std::to_string(EHLC_TEST_DDS_DOMAIN_INTRUDER), "stepped", log);
  StopFlag stop;
  NodeOptions o;
  o.domain = EHLC_TEST_DDS_DOMAIN_INTRUDER;
  o.timing = LinkTiming::kStepped;
  o.max_seconds = 50;
  Controller controller(o, stop);

  const Participant intruder(EHLC_TEST_DDS_DOMAIN_INTRUDER);
  const Topics topics(intruder.get());
  Writer<ehlc_ActuatorCommand> commands =
      make_writer<ehlc_ActuatorCommand>(topics, topics.command, "ehlc_actuator_command");
  Qos state_qos;
  topic_qos("ehlc_actuator_state", state_qos);
  Reader<ehlc_ActuatorState> states(intruder.get(), topics.state, state_qos, "ehlc_actuator_state");
  std::atomic<bool> done{false};
  std::atomic<std::uint64_t> written{0};
  std::thread writer([&] {
    while (!done.load(std::memory_order_acquire)) {
      bool any = false;
      while (const std::optional<ehlc_ActuatorState> s = states.take()) {
        ehlc_ActuatorCommand c{};
        c.actuator_id = 1;
        c.state_sequence = s->sequence_number;
        c.motor_speed_rad_s = 300.0;  // full speed, outward
        c.mode = ehlc_COMMAND_RUN;
        commands.write(c);
        written.fetch_add(1, std::memory_order_relaxed);
        any = true;
      }
      if (!any) std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  });
  struct Joiner {
    std::atomic<bool>& done;
    std::thread& t;
    ~Joiner() {
      done.store(true, std::memory_order_release);
      t.join();
    }
  } joiner{done, writer};

  const PlantConfig rig = load_plant("");
  const RunInfo d = test::node_run("intruder-test", kTicks, rig);
  rt::RuntimeConfig c;
  c.loop.mode = rt::Mode::kLockstep;
  c.loop.ticks = kTicks;
  const control::CompensationLaw law{control::CompensationConfig{}};
  const fuzzy::RuleBase model = io::default_compensator();
  const control::Reference reference;
  ReferenceSetpoints setpoints(reference, c.loop.period_ns);
  std::ostringstream out;
  const CompensationResult r = controller.run(
      d, law, model, c, setpoints, [](const CompensationRecord&) {}, out);
  ASSERT_FALSE(r.ended_early) << out.str();
  ASSERT_TRUE(plant.wait(std::chrono::seconds(10)).has_value()) << "the plant node did not end with the run";

  // The same run in process: the plant node's actuator (seed 1) from y = 0.125 m.
  const CompensationResult local = test::in_process(rig, law, model, c, reference);

  std::ifstream in(log);
  const std::string said((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::printf("  the intruder wrote %llu commands; over DDS hash %llx, in process %llx\n",
              static_cast<unsigned long long>(written.load()), static_cast<unsigned long long>(r.command_hash),
              static_cast<unsigned long long>(local.command_hash));
  EXPECT_GT(written.load(), kTicks / 2) << "the intruder hardly wrote: nothing was tried";
  EXPECT_NE(said.find("rejected: the axis is bound to the controller of run 1"), std::string::npos) << said;
  EXPECT_NE(said.find("1 other command writers rejected"), std::string::npos) << said;
  EXPECT_EQ(r.command_hash, local.command_hash) << "an intruder's command reached the plant";
}

}  // namespace
}  // namespace ehlc::io::dds
