#include "ehlc/rt/runtime.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "../support/alloc_guard.h"
#include "ehlc/rt/control_tick.h"
#include "ehlc/rt/snapshot_buffer.h"
#include "ehlc/rt/spsc_ring.h"

namespace ehlc::rt {
namespace {

using engine::Partition;
using engine::RuleBase;

// The compensator h*(y_ref, v, y) on the rig's ranges, empty: everything it knows it learns.
RuleBase empty_compensator() {
  return RuleBase({Partition::uniform("y_ref", 0.0, 0.25, 15), Partition::uniform("v", -0.05, 0.05, 15),
                   Partition::uniform("y", 0.0, 0.25, 15)},
                  "omega");
}

constexpr engine::Reference kSine{engine::Reference::Shape::kSine, 0.125, 0.05, 0.1};

RunResult run_mode(Mode mode, std::uint64_t ticks, std::uint32_t lag = 200, SampleSink sink = {}) {
  engine::Actuator plant{engine::ActuatorParams{}};
  plant.reset(kSine.at(0.0));
  SimulatedPlant io(plant, 1e-3);
  RuntimeConfig c;
  c.mode = mode;
  c.ticks = ticks;
  c.activation_lag_ticks = lag;
  return run(io, kSine, empty_compensator(), c, sink);
}

TEST(Runtime, SingleThreadLockstepAndRealtimeGiveTheSameCommands) {
  const RunResult single = run_mode(Mode::kSingleThread, 4000, 400);
  const RunResult lockstep = run_mode(Mode::kLockstep, 4000, 400);
  const RunResult realtime = run_mode(Mode::kRealtime, 4000, 400);
  std::printf("  single %016llx, lockstep %016llx, realtime %016llx; %llu snapshots applied, realtime: %llu late, "
              "%llu overruns, wake-up %s\n",
              static_cast<unsigned long long>(single.command_hash), static_cast<unsigned long long>(lockstep.command_hash),
              static_cast<unsigned long long>(realtime.command_hash),
              static_cast<unsigned long long>(single.stats.snapshots_applied),
              static_cast<unsigned long long>(realtime.stats.late_snapshots),
              static_cast<unsigned long long>(realtime.stats.overruns), realtime.stats.wake_latency.summary_us().c_str());
  EXPECT_GT(single.stats.snapshots_applied, 15U);  // learning really changed the compensator
  EXPECT_EQ(lockstep.command_hash, single.command_hash);
  EXPECT_EQ(lockstep.stats.snapshots_applied, single.stats.snapshots_applied);
  EXPECT_EQ(lockstep.final_rules, single.final_rules);
  // Real time equals the reference when no snapshot was late (a learning step of
  // microseconds has at least one batch, 200 ms, of margin); a late one is counted, and
  // would explain a difference, so the comparison is skipped then rather than failed.
  if (realtime.stats.late_snapshots > 0) {
    GTEST_SKIP() << realtime.stats.late_snapshots << " snapshots were late: the machine stalled the learner";
  }
  EXPECT_EQ(realtime.stats.snapshots_applied, single.stats.snapshots_applied);
  EXPECT_EQ(realtime.command_hash, single.command_hash);
  EXPECT_EQ(realtime.stats.ticks, 4000U);
  EXPECT_EQ(realtime.stats.wake_latency.count(), 4000U);
}

TEST(Runtime, WithoutLearningTheCompensatorStaysAsItWas) {
  engine::Actuator plant{engine::ActuatorParams{}};
  SimulatedPlant io(plant, 1e-3);
  RuntimeConfig c;
  c.mode = Mode::kLockstep;
  c.ticks = 2000;
  c.learn = false;
  const RunResult r = run(io, kSine, empty_compensator(), c);
  EXPECT_EQ(r.snapshots_published, 0U);
  EXPECT_EQ(r.final_rules, empty_compensator());
}

TEST(Runtime, LegacySerialLoopRunsAndDiffersFromTheDoubleBuffer) {
  const RunResult legacy = run_mode(Mode::kLegacy, 4000);
  const RunResult single = run_mode(Mode::kSingleThread, 4000);
  EXPECT_NE(legacy.command_hash, single.command_hash);
  EXPECT_GT(legacy.snapshots_published, 15U);
}

TEST(Runtime, ASlowLearnerDelaysOnlyTheSnapshots) {
  engine::Actuator plant{engine::ActuatorParams{}};
  SimulatedPlant io(plant, 1e-3);
  RuntimeConfig c;
  c.mode = Mode::kRealtime;
  c.ticks = 3000;
  c.injected_learner_delay = std::chrono::seconds(1);
  const RunResult r = run(io, kSine, empty_compensator(), c);
  const double wall_s = static_cast<double>(r.stats.loop_wall_ns) * 1e-9;
  std::printf("  slow learner: %llu snapshots applied, %llu late (up to %llu ticks), compute %s, %llu overruns\n",
              static_cast<unsigned long long>(r.stats.snapshots_applied),
              static_cast<unsigned long long>(r.stats.late_snapshots),
              static_cast<unsigned long long>(r.stats.max_snapshot_delay_ticks), r.stats.compute.summary_us().c_str(),
              static_cast<unsigned long long>(r.stats.overruns));
  EXPECT_EQ(r.stats.ticks, 3000U);
  EXPECT_GT(r.stats.late_snapshots, 0U);
  EXPECT_GT(r.stats.max_snapshot_delay_ticks, 500U);
  // No tick waited for the learner: the longest tick is far below the learner's 1 s.
  EXPECT_LT(r.stats.compute.max_ns(), 100'000'000U);
  // The loop kept its period: 3000 ticks of 1 ms took about 3 s, not 1 s per batch on top.
  std::printf("  fast loop wall time %.3f s for 3000 ticks of 1 ms\n", wall_s);
  EXPECT_LT(wall_s, 3.5);
}

TEST(Runtime, TenKilohertzIsDeterministicAndRunsInRealTime) {
  auto run_10khz = [](Mode mode) {
    engine::Actuator plant{engine::ActuatorParams{}};
    plant.reset(kSine.at(0.0));
    SimulatedPlant io(plant, 1e-4);
    RuntimeConfig c;
    c.mode = mode;
    c.period_ns = 100'000;
    c.ticks = 10000;  // 1 s
    c.batch_ticks = 2000;  // 200 ms batches, as at 1 kHz
    c.activation_lag_ticks = 4000;
    return run(io, kSine, empty_compensator(), c);
  };
  const RunResult single = run_10khz(Mode::kSingleThread);
  const RunResult lockstep = run_10khz(Mode::kLockstep);
  const RunResult realtime = run_10khz(Mode::kRealtime);
  std::printf("  10 kHz real time: %llu ticks in %.3f s, %llu overruns, wake-up %s\n",
              static_cast<unsigned long long>(realtime.stats.ticks), static_cast<double>(realtime.stats.loop_wall_ns) * 1e-9,
              static_cast<unsigned long long>(realtime.stats.overruns), realtime.stats.wake_latency.summary_us().c_str());
  EXPECT_EQ(lockstep.command_hash, single.command_hash);
  EXPECT_EQ(realtime.stats.ticks, 10000U);
  EXPECT_GE(realtime.stats.loop_wall_ns, 990'000'000);  // paced at 100 us, not free-running
  if (realtime.stats.late_snapshots == 0) {
    EXPECT_EQ(realtime.command_hash, single.command_hash);
  }
}

TEST(Runtime, ALearntRuleOutOfBoundsIsRejectedAndCounted) {
  engine::Actuator plant{engine::ActuatorParams{}};
  plant.reset(kSine.at(0.0));
  SimulatedPlant io(plant, 1e-3);
  RuntimeConfig c;
  c.mode = Mode::kLockstep;
  c.ticks = 2000;
  c.consequent_bound = 1.0;  // the pump speeds it sees are far larger
  const RunResult r = run(io, kSine, empty_compensator(), c);
  EXPECT_EQ(r.snapshots_rejected, r.snapshots_published);
  EXPECT_GT(r.snapshots_rejected, 5U);
  EXPECT_EQ(r.final_rules, empty_compensator());  // every bad result dropped, the last good kept
}

TEST(Runtime, RejectsInvalidConfigurations) {
  engine::Actuator plant{engine::ActuatorParams{}};
  SimulatedPlant io(plant, 1e-3);
  RuntimeConfig c;
  c.batch_ticks = 0;
  EXPECT_THROW(run(io, kSine, empty_compensator(), c), std::invalid_argument);
  c = RuntimeConfig{};
  c.activation_lag_ticks = 0;
  EXPECT_THROW(run(io, kSine, empty_compensator(), c), std::invalid_argument);
  c = RuntimeConfig{};
  c.activation_lag_ticks = 9000;
  EXPECT_THROW(run(io, kSine, empty_compensator(), c), std::invalid_argument);
}

TEST(RealTime, AControlTickMakesNoHeapCallAndTakesNoLock) {
  if (!test::AllocationGuard::available()) GTEST_SKIP() << "sanitizer builds replace the allocator";
  engine::Actuator plant{engine::ActuatorParams{}};
  SimulatedPlant io(plant, 1e-3);
  RuntimeConfig c;
  RuleBase h = empty_compensator();
  for (std::uint32_t cell = 0; cell < h.cell_count(); cell += 3) h.set_rule(cell, 10.0, 1.0F);
  struct Snap {
    RuleBase rules;
    std::uint64_t version;
  };
  SnapshotBuffer<Snap> buffer(Snap{h, 0});
  SpscRing<TickSample, 1024> ring;
  ControlTick tick(c, io, kSine);
  LoopStats stats;
  std::uint64_t version_sum = 0;
  test::AllocationGuard guard;
  for (std::uint64_t t = 0; t < 2000; ++t) {
    const Snap& s = buffer.take_from_rt();
    tick.read_from_rt(t, stats);
    const TickSample sample = tick.write_from_rt(t, tick.compensation_from_rt(s.rules), s.version);
    (void)ring.try_push(sample);
    stats.compute.record(static_cast<std::int64_t>(t));
    version_sum += sample.snapshot_version;
  }
  EXPECT_EQ(guard.calls(), 0U);
  EXPECT_EQ(guard.lock_calls(), 0U);
  EXPECT_GT(ring.overflows(), 0U);  // the ring filled up and the tick went on
  EXPECT_EQ(version_sum, 0U);
}

TEST(RealtimeSetup, ReportsWhatCouldNotBeApplied) {
  ThreadRealtimeConfig c;
  c.enabled = true;
  c.cpu = 4095;       // no such CPU
  c.priority = 1000;  // no such priority
  RealtimeReport report;
  std::thread t([&] { report = apply_realtime_to_this_thread(c, "probe"); });
  t.join();
  const std::string s = report.summary();
  EXPECT_NE(s.find("NOT applied: probe: CPU affinity 4095"), std::string::npos) << s;
  EXPECT_NE(s.find("NOT applied: probe: SCHED_FIFO priority 1000"), std::string::npos) << s;
  EXPECT_NE(s.find("applied: probe: prefaulted 256 KiB of stack"), std::string::npos) << s;
  ThreadRealtimeConfig off;
  EXPECT_NE(apply_realtime_to_this_thread(off, "idle").summary().find("real-time settings off"), std::string::npos);
}

// The real fast loop, in real-time mode with snapshots switching: a plant wrapper starts a
// counter on the fast thread at the first tick and reads it at the last.
class CountingPlant final : public PlantIo {
 public:
  CountingPlant(PlantIo& inner, std::uint64_t last_tick) : inner_(inner), last_(last_tick) {}
  bool read_from_rt(std::uint64_t tick, SensorTick& out) noexcept override {
    if (tick == 1) guard_.emplace();  // tick 0 may still be setting up the thread
    return inner_.read_from_rt(tick, out);
  }
  void write_from_rt(std::uint64_t tick, double omega) noexcept override {
    inner_.write_from_rt(tick, omega);
    if (tick == last_ && guard_) {
      heap_calls_ = guard_->calls();
      lock_calls_ = guard_->lock_calls();
      guard_.reset();
    }
  }
  std::size_t heap_calls_ = 999;
  std::size_t lock_calls_ = 999;

 private:
  PlantIo& inner_;
  std::uint64_t last_;
  std::optional<test::AllocationGuard> guard_;
};

TEST(RealTime, TheRealTimeFastLoopMakesNoHeapCallAndTakesNoLock) {
  if (!test::AllocationGuard::available()) GTEST_SKIP() << "sanitizer builds replace the allocator";
  engine::Actuator plant{engine::ActuatorParams{}};
  plant.reset(kSine.at(0.0));
  SimulatedPlant sim(plant, 1e-3);
  CountingPlant io(sim, 1998);
  RuntimeConfig c;
  c.mode = Mode::kRealtime;
  c.ticks = 2000;
  const RunResult r = run(io, kSine, empty_compensator(), c, [](const TickSample&) {});
  EXPECT_GT(r.stats.snapshots_applied, 5U);  // snapshots switched during the measured ticks
  EXPECT_EQ(io.heap_calls_, 0U);
  EXPECT_EQ(io.lock_calls_, 0U);
}

TEST(Runtime, TelemetryGetsEverySampleInLockstep) {
  std::uint64_t count = 0;
  std::uint64_t next = 0;
  bool in_order = true;
  const RunResult r = run_mode(Mode::kLockstep, 3000, 200, [&](const TickSample& s) {
    in_order = in_order && s.tick == next;
    next = s.tick + 1;
    ++count;
  });
  EXPECT_EQ(count, 3000U);
  EXPECT_TRUE(in_order);
  EXPECT_EQ(r.telemetry_ring_overflows, 0U);
}

TEST(RealTime, TheLockCounterSeesALock) {
  if (!test::AllocationGuard::available()) GTEST_SKIP() << "sanitizer builds replace the allocator";
  std::mutex m;
  test::AllocationGuard guard;
  { std::lock_guard<std::mutex> lock(m); }
  EXPECT_GE(guard.lock_calls(), 1U);
}

}  // namespace
}  // namespace ehlc::rt

namespace ehlc::rt {
namespace {

RuleBase constant_model(std::size_t inputs, double value) {
  std::vector<Partition> p;
  for (std::size_t j = 0; j < inputs; ++j) p.push_back(Partition::uniform("x" + std::to_string(j), -1e7, 1e7, 2));
  RuleBase rb(std::move(p), "u");
  for (std::uint32_t cell = 0; cell < rb.cell_count(); ++cell) rb.set_rule(cell, value, 1.0F);
  return rb;
}

// A plant that reports fixed sensors and records the last command.
class FixedPlant final : public PlantIo {
 public:
  bool read_from_rt(std::uint64_t tick, SensorTick& out) noexcept override {
    out = {tick, {0.120, 0.01, 20.0, 5.0e5}};
    return true;
  }
  void write_from_rt(std::uint64_t, double omega) noexcept override { last = omega; }
  double last = 0.0;
};

TEST(Controllers, DirectCompensationRegulatesTowardsTheInverseModelsPosition) {
  FixedPlant io;
  RuntimeConfig c;
  c.controller = Controller::kDirect;
  ControlTick tick(c, io, kSine);
  LoopStats stats;
  tick.read_from_rt(0, stats);
  const RuleBase g = constant_model(3, 0.125);  // y*_ref = 0.125 m whatever the inputs
  const TickSample s = tick.write_from_rt(0, tick.compensation_from_rt(g), 0);
  EXPECT_DOUBLE_EQ(s.y_cmd_m, 0.125);
  EXPECT_DOUBLE_EQ(s.omega_comp_rad_s, 0.0);
  EXPECT_DOUBLE_EQ(io.last, c.regulator.gain_rad_s_per_m * (0.125 - 0.120));
}

TEST(Controllers, IndirectCompensationAddsTheModelToTheRegulator) {
  FixedPlant io;
  RuntimeConfig c;
  c.load_pressure_input = true;
  c.compensate_from_tick = 5;
  ControlTick tick(c, io, kSine);
  LoopStats stats;
  const RuleBase h = constant_model(4, 7.0);
  tick.read_from_rt(0, stats);
  EXPECT_FALSE(tick.compensation_from_rt(h).defined);  // the P regulator alone before tick 5
  tick.read_from_rt(5, stats);
  const TickSample s = tick.write_from_rt(5, tick.compensation_from_rt(h), 0);
  EXPECT_DOUBLE_EQ(s.omega_comp_rad_s, 7.0);
  EXPECT_DOUBLE_EQ(io.last, s.omega_p_rad_s + 7.0);
  std::array<double, 4> x{};
  EXPECT_EQ(compensator_inputs(c, 0.13, {0.12, 0.01, 20.0, 5.0e5}, x), 4U);
  EXPECT_EQ(x, (std::array<double, 4>{0.13, 0.01, 0.12, 5.0e5}));
}

TEST(Controllers, TheModelMustHaveTheControllersInputs) {
  engine::Actuator plant{engine::ActuatorParams{}};
  SimulatedPlant io(plant, 1e-3);
  RuntimeConfig c;
  c.ticks = 10;
  c.load_pressure_input = true;
  try {
    (void)run(io, kSine, empty_compensator(), c);
    FAIL() << "a 3-input model was accepted for h*(y_ref, v, y, P_l)";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "the compensator h*(y_ref, v, y, P_l) needs 4 inputs; the model has 3");
  }
}

// Every controller and learning rule, with compensation switched on at 0.5 s and learning at
// 1 s: lockstep equals the single-thread reference, and the legacy loop runs and differs.
TEST(Controllers, EveryControllerIsDeterministicAcrossModes) {
  struct Case {
    const char* name;
    Controller controller;
    LearningRule rule;
    bool pressure;
  };
  for (const Case& k : {Case{"indirect, measured", Controller::kIndirect, LearningRule::kMeasuredRelation, false},
                        Case{"indirect, feedback error", Controller::kIndirect, LearningRule::kFeedbackError, false},
                        Case{"indirect with P_l", Controller::kIndirect, LearningRule::kMeasuredRelation, true},
                        Case{"direct, feedback error", Controller::kDirect, LearningRule::kFeedbackError, false}}) {
    RuleBase model = k.controller == Controller::kDirect
                         ? RuleBase({Partition::uniform("y_ref", 0.0, 0.25, 9), Partition::uniform("omega", -160, 160, 9),
                                     Partition::uniform("v", -0.05, 0.05, 9)},
                                    "y_cmd")
                     : k.pressure ? RuleBase({Partition::uniform("y_ref", 0.0, 0.25, 7), Partition::uniform("v", -0.05, 0.05, 7),
                                              Partition::uniform("y", 0.0, 0.25, 7), Partition::uniform("P_l", -2e6, 2e6, 7)},
                                             "omega")
                                  : empty_compensator();
    if (k.controller == Controller::kDirect) {
      for (std::uint32_t cell = 0; cell < model.cell_count(); ++cell) {
        model.set_rule(cell, model.inputs()[0].centres()[cell % 9], 1.0F);  // g* = y_ref to start
      }
    }
    std::uint64_t hashes[3] = {};
    std::uint64_t applied = 0;
    for (const Mode mode : {Mode::kSingleThread, Mode::kLockstep, Mode::kLegacy}) {
      engine::Actuator plant{engine::ActuatorParams{}};
      plant.reset(kSine.at(0.0));
      SimulatedPlant io(plant, 1e-3);
      RuntimeConfig c;
      c.mode = mode;
      c.ticks = 3000;
      c.controller = k.controller;
      c.learning_rule = k.rule;
      c.load_pressure_input = k.pressure;
      c.feedback_error_rate = k.controller == Controller::kDirect ? 1e-2 : 3e-3;
      c.compensate_from_tick = 500;
      c.learn_from_tick = 1000;
      const RunResult r = run(io, kSine, model, c);
      hashes[static_cast<int>(mode == Mode::kSingleThread ? 0 : mode == Mode::kLockstep ? 1 : 2)] = r.command_hash;
      if (mode == Mode::kSingleThread) applied = r.stats.snapshots_applied;
    }
    std::printf("  %-26s single %016llx lockstep %016llx legacy %016llx\n", k.name,
                static_cast<unsigned long long>(hashes[0]), static_cast<unsigned long long>(hashes[1]),
                static_cast<unsigned long long>(hashes[2]));
    EXPECT_EQ(hashes[0], hashes[1]) << k.name;
    EXPECT_NE(hashes[0], hashes[2]) << k.name;
    EXPECT_GE(applied, 9U) << k.name;  // batches ending at 1199 ... 2599, each 200 ticks later
  }
}

TEST(RealTime, DirectAndFourInputTicksMakeNoHeapCall) {
  if (!test::AllocationGuard::available()) GTEST_SKIP() << "sanitizer builds replace the allocator";
  engine::Actuator plant{engine::ActuatorParams{}};
  SimulatedPlant io(plant, 1e-3);
  for (const bool direct : {true, false}) {
    RuntimeConfig c;
    c.controller = direct ? Controller::kDirect : Controller::kIndirect;
    c.load_pressure_input = !direct;
    const RuleBase model = constant_model(direct ? 3 : 4, direct ? 0.125 : 5.0);
    ControlTick tick(c, io, kSine);
    LoopStats stats;
    double sum = 0.0;
    test::AllocationGuard guard;
    for (std::uint64_t t = 0; t < 1000; ++t) {
      tick.read_from_rt(t, stats);
      sum += tick.write_from_rt(t, tick.compensation_from_rt(model), 0).omega_ref_rad_s;
    }
    EXPECT_EQ(guard.calls(), 0U);
    EXPECT_EQ(guard.lock_calls(), 0U);
    EXPECT_TRUE(std::isfinite(sum));
  }
}

}  // namespace
}  // namespace ehlc::rt
