// The runtime with the paper's controllers (control::CompensationLaw) on the simulated
// actuator: determinism across modes, pacing, snapshot handling, refusal of bad settings, and
// the real-time contract of the fast loop proven by the allocation and lock counter.
#include "ehlc/rt/runtime.h"

#include <sched.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "../support/alloc_guard.h"
#include "ehlc/io/rig/compensation_runtime.h"
#include "ehlc/io/rig/local_rig.h"
#include "ehlc/rt/activation.h"
#include "ehlc/rt/clock.h"
#include "ehlc/rt/config.h"
#include "ehlc/rt/detail/fast_tick.h"
#include "ehlc/rt/snapshot_buffer.h"
#include "ehlc/rt/spsc_ring.h"

namespace ehlc::rt {
namespace {

using control::CompensationConfig;
using control::CompensationLaw;
using fuzzy::Partition;
using fuzzy::RuleBase;
using Record = io::CompensationRecord;
using Result = io::CompensationResult;

using io::default_compensator;

constexpr control::Reference kSine{control::Reference::Shape::kSine, 0.125, 0.05, 0.1};

// The simulated actuator behind the boundary, at rest at the reference's start, tracking kSine.
struct Rig : io::LocalRig {
  explicit Rig(std::int64_t period_ns = 1'000'000) : io::LocalRig(plant::ActuatorParams{}, kSine, period_ns) {}
};

RuntimeConfig config(Mode mode, std::uint64_t ticks, std::uint32_t lag = 200) {
  RuntimeConfig c;
  c.loop.mode = mode;
  c.loop.ticks = ticks;
  c.schedule.activation_lag_ticks = lag;
  return c;
}

Result run_mode(Mode mode, std::uint64_t ticks, std::uint32_t lag = 200,
                const RecordSink<control::CompensationSample>& sink = {}) {
  Rig rig;
  const CompensationLaw law(CompensationConfig{});
  return run(rig.plant, rig.setpoints, law, default_compensator(), config(mode, ticks, lag), sink);
}

// ---- snapshots in real time, checked from the run's activation log (TestHooks::activation_log)

// The log's storage for a run of `ticks` ticks, sized before the run (the threads never grow it).
ActivationLog sized_log(std::uint64_t ticks) {
  ActivationLog log;
  log.tick_check_ns.assign(ticks, 0);
  log.applied.resize(64);
  log.published_ns.assign(64, 0);
  return log;
}

// The activation ticks of every snapshot due within the run, in order, as the schedule gives them.
std::vector<std::uint64_t> due_activation_ticks(const RuntimeConfig& c) {
  const ActivationSchedule schedule(c.schedule, c.loop.ticks);
  std::vector<std::uint64_t> due;
  for (std::uint64_t end = c.schedule.batch_ticks - 1; end < c.loop.ticks; end += c.schedule.batch_ticks) {
    if (schedule.publishes(end)) due.push_back(schedule.activation_tick(end));
  }
  EXPECT_EQ(due.size(), schedule.activations());
  return due;
}

// Two CLOCK_MONOTONIC stamps taken on two cores are ordered as the events they bracket only up
// to the time a store takes to reach the other core: a release store may still sit in the
// learner core's store buffer while that core reads the clock (x86 reads the clock without
// draining it), for some 100 ns. The comparisons below allow this much, far below a period
// (1 ms here, 100 us at 10 kHz), so a snapshot applied one tick off still shows.
constexpr std::int64_t kStoreVisibleNs = 2'000;

struct Applied {
  std::uint64_t on_time = 0;
  std::uint64_t late = 0;
};

// Checks a real-time run's activation log against the schedule and the run's counters; returns
// how many of the snapshots applied were applied at their activation tick and how many later.
Applied check_activation_log(const ActivationLog& log, const RuntimeConfig& c, const Result& r) {
  const std::vector<std::uint64_t> due = due_activation_ticks(c);
  EXPECT_LT(log.applied_count, log.applied.size()) << "the log's storage was too small";
  EXPECT_LT(r.snapshots_published, log.published_ns.size()) << "the log's storage was too small";
  EXPECT_EQ(log.applied_count, r.stats.snapshots_applied);
  EXPECT_LE(log.applied_count, r.snapshots_published);
  EXPECT_LE(log.applied_count, due.size());
  // Every tick that ran looked for a snapshot, one after the other; the others were skipped.
  std::uint64_t unordered_checks = 0;
  std::uint64_t unstamped = 0;
  std::int64_t previous = 0;
  // (to the run's last tick: ticks skipped at its end are after stats.ticks, the last that ran)
  const std::uint64_t run_ticks = r.ended_early ? r.stats.ticks : c.loop.ticks;
  for (std::uint64_t t = 0; t < run_ticks && t < log.tick_check_ns.size(); ++t) {
    if (log.tick_check_ns[t] == 0) {
      ++unstamped;
      continue;
    }
    if (log.tick_check_ns[t] <= previous) ++unordered_checks;
    previous = log.tick_check_ns[t];
  }
  EXPECT_EQ(unordered_checks, 0U) << "ticks stamped before the tick before them";
  EXPECT_EQ(unstamped, r.stats.skipped_ticks) << "ticks without a check stamp that were not skipped";
  // The last tick that ran before `t` (a skipped tick has no stamp), or none.
  const auto ran_before = [&](std::uint64_t t) -> std::optional<std::uint64_t> {
    for (std::uint64_t p = t; p > 0; --p) {
      if (log.tick_check_ns[p - 1] != 0) return p - 1;
    }
    return std::nullopt;
  };
  std::uint64_t version = 0;
  Applied counts;
  std::uint64_t max_delay = 0;
  for (std::size_t n = 0; n < log.applied_count && n < due.size() && n < log.applied.size(); ++n) {
    const ActivationLog::Applied& a = log.applied[n];
    // a batch refused (or unlearnt: ticks skipped in it) republishes the version before it
    EXPECT_TRUE(a.version == version || a.version == version + 1) << "snapshot " << n;
    version = a.version;
    EXPECT_EQ(a.activation_tick, due[n]) << "snapshot " << n << " is not the schedule's";
    EXPECT_GE(a.applied_tick, due[n]) << "snapshot " << n << " was applied before its activation tick";
    if (a.applied_tick < due[n] || a.applied_tick >= log.tick_check_ns.size()) continue;
    const std::int64_t published = log.published_ns[n];
    // The learner stamps published_ns after the release store of publish(); the fast thread
    // stamps tick_check_ns before the acquire load of its peek. A publish stamped before the
    // check of the activation tick was therefore visible to that tick's peek, which takes it.
    if (log.tick_check_ns[due[n]] != 0 && published + kStoreVisibleNs < log.tick_check_ns[due[n]]) {
      EXPECT_EQ(a.applied_tick, due[n]) << "snapshot " << n << " was on time and applied late";
    }
    if (a.applied_tick == due[n]) {
      ++counts.on_time;
      continue;
    }
    ++counts.late;
    if (a.applied_tick - due[n] > max_delay) max_delay = a.applied_tick - due[n];
    // Late: the tick before the one that took it, at or after its activation tick, did not
    // take it, so that tick's peek did not see the publish (or saw the snapshot before, which
    // it took: the learner publishes the next one only after that take). Its check stamp came
    // before its peek, the peek before the store became visible, the store before the publish
    // stamp: check < published. A snapshot that arrived before a check and was left there
    // for a tick or more would break this.
    // A tick skipped has no peek: the one that ran before it, if at or after the activation tick.
    const std::optional<std::uint64_t> before = ran_before(a.applied_tick);
    if (!before || *before < due[n]) continue;  // the first tick that ran since it was due took it
    EXPECT_LT(log.tick_check_ns[*before], published + kStoreVisibleNs)
        << "snapshot " << n << " (due at " << due[n] << ") arrived before the check of tick " << *before
        << " and was applied only at " << a.applied_tick;
  }
  // Late: those applied after their tick, and those due that never arrived.
  EXPECT_EQ(r.stats.late_snapshots, counts.late + (due.size() - log.applied_count));
  EXPECT_EQ(r.stats.max_snapshot_delay_ticks, max_delay);
  return counts;
}

// Batches of 200 ticks of 1 ms, each snapshot active five batches after its batch's end: 20
// activations in 5000 ticks.
RuntimeConfig activation_config(Mode mode) {
  RuntimeConfig c = config(mode, 5000);
  c.schedule.activation_lag_ticks = 5 * c.schedule.batch_ticks;
  c.safety.overruns_trip = 1'000'000;  // the VM overruns ticks in a row: the trip is safety_test's
  // Logical time is what these test: the missed ticks of an overrun run late rather than being
  // skipped (the skip-ahead is safety_test's), so a stall of the VM changes no command.
  c.test.catch_up_after_overruns = true;
  return c;
}

Result run_config(const RuntimeConfig& c) {
  Rig rig(c.loop.period_ns);
  return run(rig.plant, rig.setpoints, CompensationLaw(CompensationConfig{}), default_compensator(), c);
}

void print_run(const char* name, const Result& r, const Applied& a) {
  std::printf(
      "  %s: hash %016llx, %llu snapshots applied (%llu at their tick, %llu late), %llu late in all, %llu "
      "overruns, wake-up %s\n",
      name, static_cast<unsigned long long>(r.command_hash), static_cast<unsigned long long>(r.stats.snapshots_applied),
      static_cast<unsigned long long>(a.on_time), static_cast<unsigned long long>(a.late),
      static_cast<unsigned long long>(r.stats.late_snapshots), static_cast<unsigned long long>(r.stats.overruns),
      r.stats.wake_latency.summary_us().c_str());
}

TEST(RealTime, SnapshotsActivateAtTheirTickAndLateOnesAtTheFirstTickAfterArrival) {
  // A prompt learner, the activation lag five batches: its snapshots come a whole lag early, and
  // the exchange holds them (kSnapshotSlots), so the learner never waits for a slot and every
  // snapshot is applied at its own tick (logical time: the overruns catch up here).
  RuntimeConfig c = activation_config(Mode::kRealtime);
  ActivationLog log = sized_log(c.loop.ticks);
  c.test.activation_log = &log;
  const Result prompt = run_config(c);
  const Applied a = check_activation_log(log, c, prompt);
  print_run("prompt learner", prompt, a);
  std::printf("    %llu publish timeouts\n", static_cast<unsigned long long>(prompt.publish_timeouts));
  EXPECT_EQ(prompt.stats.ticks, c.loop.ticks);
  EXPECT_EQ(prompt.publish_timeouts, 0U) << "the learner waited for the fast thread";
  EXPECT_EQ(a.on_time, due_activation_ticks(c).size()) << "a snapshot not applied at its own tick";
  EXPECT_EQ(a.late, 0U);

  // A slow learner (300 ms a batch, batches of 200 ms) falls behind whatever the exchange
  // holds: snapshot n arrives about 0.5 + 0.3 n s in, due at 1.2 + 0.2 n s. The first eight
  // are on time, the later ones published before the end are applied late; the rest never arrive.
  RuntimeConfig slow_config = activation_config(Mode::kRealtime);
  slow_config.test.learner_delay = std::chrono::milliseconds(300);
  ActivationLog slow_log = sized_log(slow_config.loop.ticks);
  slow_config.test.activation_log = &slow_log;
  const Result slow = run_config(slow_config);
  const Applied s = check_activation_log(slow_log, slow_config, slow);
  print_run("slow learner", slow, s);
  EXPECT_EQ(slow.stats.ticks, slow_config.loop.ticks);
  EXPECT_GE(s.on_time, 1U);
  EXPECT_GE(s.late, 1U);
}

// Real time gives the reference's commands when every snapshot was applied at its tick (then
// the fast thread ran the same models at the same ticks); a late one changes them, so the runs
// with one are left out, up to three tries. Lockstep gives them whatever the timing.
// A run's commands by tick (the run's ticks, not the safe stop's after them).
struct CommandLog {
  explicit CommandLog(std::uint64_t ticks) : omega(ticks, std::numeric_limits<double>::quiet_NaN()), skip(ticks, 0) {}
  std::vector<double> omega;
  std::vector<std::uint32_t> skip;  // skipped_before of each tick's record
  RecordSink<control::CompensationSample> sink() {
    return [this](const Record& r) {
      if (r.tick >= omega.size()) return;
      omega[r.tick] = r.command.omega_ref_rad_s;
      skip[r.tick] = r.skipped_before;
    };
  }
};

Result run_logged(const RuntimeConfig& c, CommandLog& commands) {
  Rig rig(c.loop.period_ns);
  return run(rig.plant, rig.setpoints, CompensationLaw(CompensationConfig{}), default_compensator(), c,
             commands.sink());
}

// Real time gives the reference's commands, tick for tick, up to the first tick that the
// machine's timing changed: the first at which a snapshot was applied late (the overruns catch
// up here: TestHooks::catch_up_after_overruns). Up to four tries; it fails unless one compared
// past four snapshot activations.
TEST(RealTime, RealTimeGivesTheSingleThreadCommandsUntilTheTimingIntervenes) {
  const RuntimeConfig reference_config = activation_config(Mode::kSingleThread);
  CommandLog reference(reference_config.loop.ticks);
  const Result single = run_logged(reference_config, reference);
  const Result lockstep = run_config(activation_config(Mode::kLockstep));
  EXPECT_EQ(single.stats.snapshots_applied, 20U);  // learning really changed the compensator
  EXPECT_EQ(lockstep.command_hash, single.command_hash);
  EXPECT_EQ(lockstep.stats.snapshots_applied, single.stats.snapshots_applied);
  EXPECT_EQ(lockstep.final_model, single.final_model);
  constexpr std::uint64_t kEnough = 2000;  // past four activations (ticks 1199, 1399, ...)
  int tries = 0;
  std::uint64_t best = 0;
  while (tries < 4 && best < kEnough) {
    ++tries;
    RuntimeConfig c = activation_config(Mode::kRealtime);
    ActivationLog log = sized_log(c.loop.ticks);
    c.test.activation_log = &log;
    CommandLog commands(c.loop.ticks);
    const Result realtime = run_logged(c, commands);
    const Applied a = check_activation_log(log, c, realtime);
    print_run("real time", realtime, a);
    std::uint64_t until = c.loop.ticks;           // the first tick the timing changed
    EXPECT_EQ(realtime.stats.skipped_ticks, 0U);  // the overruns caught up
    for (std::size_t n = 0; n < log.applied_count; ++n) {
      const ActivationLog::Applied& e = log.applied[n];
      if (e.applied_tick > e.activation_tick && e.activation_tick < until) until = e.activation_tick;
    }
    std::uint64_t differ = 0;
    for (std::uint64_t t = 0; t < until; ++t) differ += commands.omega[t] == reference.omega[t] ? 0U : 1U;
    EXPECT_EQ(differ, 0U) << "of the " << until << " ticks before the timing intervened";
    std::printf("  try %d: the reference's commands compared over ticks [0, %llu): %llu differ\n", tries,
                static_cast<unsigned long long>(until), static_cast<unsigned long long>(differ));
    best = std::max(best, until);
  }
  EXPECT_GE(best, kEnough) << "in each of " << tries << " real-time runs the timing intervened before tick " << kEnough;
}

TEST(Runtime, WithoutLearningTheCompensatorStaysAsItWas) {
  Rig rig;
  RuntimeConfig c = config(Mode::kLockstep, 2000);
  c.schedule.learn = false;
  const Result r = run(rig.plant, rig.setpoints, CompensationLaw(CompensationConfig{}), default_compensator(), c);
  EXPECT_EQ(r.snapshots_published, 0U);
  EXPECT_EQ(r.final_model, default_compensator());
}

TEST(Runtime, TheSerialCycleRunsAndDiffersFromTheTwoThreadRuntime) {
  const Result serial = run_mode(Mode::kSerialCycle, 4000);
  const Result single = run_mode(Mode::kSingleThread, 4000);
  EXPECT_NE(serial.command_hash, single.command_hash);
  EXPECT_GT(serial.snapshots_published, 15U);
}

// A plant that counts the commands written to it, and whether they came one per tick, in order.
class WriteCountingPlant final : public PlantIo {
 public:
  explicit WriteCountingPlant(PlantIo& inner) : inner_(inner) {}
  bool read_from_rt(std::uint64_t tick, control::SensorFrame& out) noexcept override {
    return inner_.read_from_rt(tick, out);
  }
  void write_from_rt(std::uint64_t tick, const control::Command& command) noexcept override {
    in_order = in_order && (writes == 0 ? tick == 0 : tick > last_);
    last_ = tick;
    ++writes;
    inner_.write_from_rt(tick, command);
  }
  std::uint64_t writes = 0;
  bool in_order = true;  // tick 0 first, then rising (a tick skipped after an overrun is never written)

 private:
  PlantIo& inner_;
  std::uint64_t last_ = 0;
};

TEST(Runtime, ASlowLearnerDelaysOnlyTheSnapshots) {
  Rig rig;
  WriteCountingPlant plant(rig.plant);
  RuntimeConfig c = config(Mode::kRealtime, 3000);
  c.test.learner_delay = std::chrono::seconds(1);  // each snapshot 800 ms after its activation tick
  c.safety.overruns_trip = 1'000'000;              // the VM overruns ticks in a row: not what this tests
  c.test.catch_up_after_overruns = true;           // every tick runs (the skip-ahead is safety_test's)
  ActivationLog log = sized_log(c.loop.ticks);
  c.test.activation_log = &log;
  const Result r = run(plant, rig.setpoints, CompensationLaw(CompensationConfig{}), default_compensator(), c);
  std::printf("  slow learner: %llu snapshots applied, %llu late (up to %llu ticks), compute %s, %llu overruns\n",
              static_cast<unsigned long long>(r.stats.snapshots_applied),
              static_cast<unsigned long long>(r.stats.late_snapshots),
              static_cast<unsigned long long>(r.stats.max_snapshot_delay_ticks), r.stats.compute.summary_us().c_str(),
              static_cast<unsigned long long>(r.stats.overruns));
  // The fast loop ran every tick it did not skip after an overrun: one wake-up and one command
  // each, in order, then the safe stop's ticks after the run.
  EXPECT_EQ(r.stats.ticks, 3000U);
  EXPECT_EQ(r.stats.wake_latency.count() + r.stats.skipped_ticks, 3000U);
  EXPECT_EQ(plant.writes, 3000U + r.stop.tail_ticks);
  EXPECT_TRUE(plant.in_order);
  // It did not wait for the learner: every snapshot applied was applied late, and its
  // activation tick had looked for it before the learner published it and gone on without it.
  ASSERT_GE(log.applied_count, 1U);  // at about 1.2 s and 2.2 s; the others would come after the end
  for (std::size_t n = 0; n < log.applied_count && n < log.applied.size(); ++n) {
    const ActivationLog::Applied& a = log.applied[n];
    EXPECT_GT(a.applied_tick, a.activation_tick) << "snapshot " << n;
    ASSERT_LT(a.activation_tick, log.tick_check_ns.size());
    EXPECT_LT(log.tick_check_ns[a.activation_tick], log.published_ns[n]) << "snapshot " << n;
  }
  EXPECT_EQ(r.stats.late_snapshots, ActivationSchedule(c.schedule, c.loop.ticks).activations());
  EXPECT_GT(r.stats.max_snapshot_delay_ticks, 500U);
  (void)check_activation_log(log, c, r);  // and each was applied at the first tick after it arrived
}

TEST(Runtime, TenKilohertzIsDeterministicAndRunsInRealTime) {
  auto config_10khz = [](Mode mode) {
    RuntimeConfig c = config(mode, 10000, 4000);  // 1 s
    c.loop.period_ns = 100'000;
    c.schedule.batch_ticks = 2000;          // 200 ms batches, as at 1 kHz
    c.safety.overruns_trip = 1'000'000;     // the VM overruns 100 us ticks in runs: not what this tests
    c.test.catch_up_after_overruns = true;  // logical time: every tick runs (the skip-ahead is safety_test's)
    return c;
  };
  const Result single = run_config(config_10khz(Mode::kSingleThread));
  const Result lockstep = run_config(config_10khz(Mode::kLockstep));
  RuntimeConfig c = config_10khz(Mode::kRealtime);
  ActivationLog log = sized_log(c.loop.ticks);
  c.test.activation_log = &log;
  const Result realtime = run_config(c);
  const Applied a = check_activation_log(log, c, realtime);
  const bool on_time = realtime.stats.late_snapshots == 0;
  std::printf(
      "  10 kHz real time: %llu ticks in %.3f s, %llu overruns, wake-up %s; %llu of 3 snapshots at their "
      "tick, %llu late: commands %s\n",
      static_cast<unsigned long long>(realtime.stats.ticks), static_cast<double>(realtime.stats.loop_wall_ns) * 1e-9,
      static_cast<unsigned long long>(realtime.stats.overruns), realtime.stats.wake_latency.summary_us().c_str(),
      static_cast<unsigned long long>(a.on_time), static_cast<unsigned long long>(realtime.stats.late_snapshots),
      on_time ? "compared" : "not compared");
  EXPECT_EQ(lockstep.command_hash, single.command_hash);
  EXPECT_EQ(realtime.stats.ticks, 10000U);
  EXPECT_EQ(realtime.stats.wake_latency.count() + realtime.stats.skipped_ticks, 10000U);
  // A lower bound that follows from the absolute deadlines (tick 0 one period after the start),
  // so it holds on any machine: paced at 100 us, not free-running.
  EXPECT_GE(realtime.stats.loop_wall_ns, 990'000'000);
  // As at 1 kHz (RealTime.RunsWithoutALateSnapshotGiveTheSingleThreadCommands, which fails
  // when no run was on time): the reference's commands when every snapshot was at its tick.
  if (on_time && realtime.stats.skipped_ticks == 0) {
    EXPECT_EQ(realtime.command_hash, single.command_hash);
  }
}

TEST(Runtime, ALearntRuleOutOfBoundsIsRejectedAndCounted) {
  Rig rig;
  CompensationConfig law;
  law.consequent_bound = 1.0;  // the pump speeds it sees are far larger
  const Result r =
      run(rig.plant, rig.setpoints, CompensationLaw(law), default_compensator(), config(Mode::kLockstep, 2000));
  EXPECT_EQ(r.snapshots_rejected, r.snapshots_published);
  EXPECT_GT(r.snapshots_rejected, 5U);
  EXPECT_EQ(r.final_model, default_compensator());  // every bad result dropped, the last good kept
}

TEST(Runtime, RejectsInvalidConfigurations) {
  Rig rig;
  const CompensationLaw law(CompensationConfig{});
  RuntimeConfig c;
  c.schedule.batch_ticks = 0;
  EXPECT_THROW(run(rig.plant, rig.setpoints, law, default_compensator(), c), std::invalid_argument);
  c = RuntimeConfig{};
  c.schedule.activation_lag_ticks = 0;
  EXPECT_THROW(run(rig.plant, rig.setpoints, law, default_compensator(), c), std::invalid_argument);
  c = RuntimeConfig{};
  c.schedule.activation_lag_ticks = 9000;
  EXPECT_THROW(run(rig.plant, rig.setpoints, law, default_compensator(), c), std::invalid_argument);
  c = RuntimeConfig{};
  c.loop.period_ns = 5'000;
  EXPECT_THROW(run(rig.plant, rig.setpoints, law, default_compensator(), c), std::invalid_argument);
}

TEST(Runtime, TheModelMustHaveTheControllersInputs) {
  Rig rig;
  CompensationConfig law;
  law.load_pressure_input = true;
  try {
    (void)run(rig.plant, rig.setpoints, CompensationLaw(law), default_compensator(), config(Mode::kLockstep, 10));
    FAIL() << "a 3-input model was accepted for h*(y_ref, v, y, P_l)";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "the compensator h*(y_ref, v, y, P_l) needs 4 inputs; the model has 3");
  }
}

// Every controller and learning rule, with compensation switched on at 0.5 s and learning at
// 1 s: lockstep equals the single-thread reference, and the serial cycle runs and differs.
TEST(Runtime, EveryControllerIsDeterministicAcrossModes) {
  struct Case {
    const char* name;
    control::Topology topology;
    control::LearningRule rule;
    bool pressure;
  };
  using control::LearningRule;
  using control::Topology;
  for (const Case& k : {Case{"indirect, measured", Topology::kIndirect, LearningRule::kRecencyMean, false},
                        Case{"indirect, feedback error", Topology::kIndirect, LearningRule::kFeedbackError, false},
                        Case{"indirect with P_l", Topology::kIndirect, LearningRule::kRecencyMean, true},
                        Case{"direct, feedback error", Topology::kDirect, LearningRule::kFeedbackError, false}}) {
    const bool direct = k.topology == Topology::kDirect;
    RuleBase model =
        direct       ? RuleBase({Partition::uniform("y_ref", 0.0, 0.25, 9), Partition::uniform("omega", -160, 160, 9),
                                 Partition::uniform("v", -0.05, 0.05, 9)},
                                "y_cmd")
        : k.pressure ? RuleBase({Partition::uniform("y_ref", 0.0, 0.25, 7), Partition::uniform("v", -0.05, 0.05, 7),
                                 Partition::uniform("y", 0.0, 0.25, 7), Partition::uniform("P_l", -2e6, 2e6, 7)},
                                "omega")
                     : default_compensator();
    if (direct) {
      for (std::uint32_t cell = 0; cell < model.cell_count(); ++cell) {
        model.set_rule(cell, model.inputs()[0].centres()[cell % 9], 1.0F);  // g* = y_ref to start
      }
    }
    CompensationConfig law;
    law.topology = k.topology;
    law.learning_rule = k.rule;
    law.load_pressure_input = k.pressure;
    law.feedback_error_rate = direct ? 1e-2 : 3e-3;
    law.compensate_from_tick = 500;
    std::uint64_t hashes[3] = {};
    std::uint64_t applied = 0;
    int i = 0;
    for (const Mode mode : {Mode::kSingleThread, Mode::kLockstep, Mode::kSerialCycle}) {
      Rig rig;
      RuntimeConfig c = config(mode, 3000);
      c.schedule.learn_from_tick = 1000;
      const Result r = run(rig.plant, rig.setpoints, CompensationLaw(law), model, c);
      hashes[i++] = r.command_hash;
      if (mode == Mode::kSingleThread) applied = r.stats.snapshots_applied;
    }
    std::printf("  %-26s single %016llx lockstep %016llx serial-cycle %016llx\n", k.name,
                static_cast<unsigned long long>(hashes[0]), static_cast<unsigned long long>(hashes[1]),
                static_cast<unsigned long long>(hashes[2]));
    EXPECT_EQ(hashes[0], hashes[1]) << k.name;
    EXPECT_NE(hashes[0], hashes[2]) << k.name;
    EXPECT_GE(applied, 9U) << k.name;  // batches ending at 1199 ... 2599, each 200 ticks later
  }
}

TEST(Runtime, TelemetryGetsEveryRecordInLockstep) {
  std::uint64_t count = 0;
  std::uint64_t next = 0;
  bool in_order = true;
  std::uint64_t tail = 0;
  const Result r = run_mode(Mode::kLockstep, 3000, 200, [&](const Record& s) {
    in_order = in_order && s.tick == next;
    next = s.tick + 1;
    ++(s.tick < 3000 ? count : tail);
  });
  EXPECT_EQ(count, 3000U);
  EXPECT_EQ(tail, r.stop.tail_ticks) << "and every tick of the safe stop after the run";
  EXPECT_TRUE(in_order);
  EXPECT_EQ(r.telemetry_ring_overflows, 0U);
}

// A plant whose frames the law refuses every third tick: counted, and the last valid one held.
class FlakyPlant final : public PlantIo {
 public:
  explicit FlakyPlant(PlantIo& inner) : inner_(inner) {}
  bool read_from_rt(std::uint64_t tick, control::SensorFrame& out) noexcept override {
    const bool ok = inner_.read_from_rt(tick, out);
    if (tick % 3 == 1) out.y_m = std::numeric_limits<double>::quiet_NaN();
    if (tick % 3 == 2) return false;
    return ok;
  }
  void write_from_rt(std::uint64_t tick, const control::Command& command) noexcept override {
    finite = finite && std::isfinite(command.omega_ref_rad_s);
    inner_.write_from_rt(tick, command);
  }
  bool finite = true;

 private:
  PlantIo& inner_;
};

TEST(Runtime, AMissingOrInvalidFrameIsCountedAndTheLastValidOneHeld) {
  Rig rig;
  FlakyPlant flaky(rig.plant);
  const Result r = run(flaky, rig.setpoints, CompensationLaw(CompensationConfig{}), default_compensator(),
                       config(Mode::kSingleThread, 3000));
  EXPECT_EQ(r.stats.invalid_frames, 1000U);
  EXPECT_EQ(r.stats.sensor_misses, 1000U);
  EXPECT_TRUE(flaky.finite);  // no NaN reached a command
}

struct Snap {
  RuleBase model;
  std::uint64_t version;
};

TEST(RealTime, AControlTickMakesNoHeapCallAndTakesNoLock) {
  if (!test::AllocationGuard::available()) GTEST_SKIP() << "sanitizer builds replace the allocator";
  Rig rig;
  WriteCountingPlant plant(rig.plant);
  RuleBase h = default_compensator();
  for (std::uint32_t cell = 0; cell < h.cell_count(); ++cell) h.set_rule(cell, 10.0, 1.0F);  // compensates anywhere
  // Version 1 (h) published before the ticks, taken by the first; the slot it frees keeps the
  // empty compensator, which the test publishes as version 2 for the second half.
  SnapshotBuffer<Snap> buffer(Snap{default_compensator(), 0});
  Snap* first = buffer.write_slot(std::chrono::seconds(1));
  ASSERT_NE(first, nullptr);
  *first = Snap{h, 1};
  ASSERT_TRUE(buffer.publish());
  SpscRing<Record, 1024> ring;
  const CompensationLaw law(CompensationConfig{});
  detail::Supervisor supervisor(SafetyConfig{}, LoopConfig{}, nullptr, nullptr);
  detail::FastTick<CompensationLaw> tick(law, plant, rig.setpoints, supervisor);
  LoopStats stats;
  constexpr std::uint64_t kTicks = 2000;
  constexpr std::uint64_t kSwitch = 1000;
  std::uint64_t wrong_version = 0;
  std::uint64_t compensated[2] = {0, 0};  // ticks before / from the switch with a compensation
  test::AllocationGuard guard;
  for (std::uint64_t t = 0; t < kTicks; ++t) {
    if (t == kSwitch) {
      // The writer's side, between two ticks: flipping the version of the free slot only.
      Snap* next = buffer.write_slot(std::chrono::nanoseconds(0));
      if (next != nullptr) {
        next->version = 2;
        (void)buffer.publish();
      }
    }
    const Snap& s = buffer.take_from_rt();
    tick.read_from_rt(t, stats);
    Record spare;  // as the fast loop does: in the ring's slot, or (full) a record of its own
    Record* slot = ring.try_claim();
    Record& record = slot != nullptr ? *slot : spare;
    tick.write_from_rt(tick.feedforward_from_rt(s.model), s.model, s.version, record);
    if (slot != nullptr) ring.publish();
    stats.compute.record(static_cast<std::int64_t>(t));
    if (record.model_version != (t < kSwitch ? 1U : 2U)) ++wrong_version;
    if (record.sample.omega_comp_rad_s != 0.0) ++compensated[t < kSwitch ? 0 : 1];
  }
  const std::size_t heap_calls = guard.calls();
  const std::size_t lock_calls = guard.lock_calls();
  EXPECT_EQ(heap_calls, 0U);
  EXPECT_EQ(lock_calls, 0U);
  // The ticks did the work: a command written every tick, computed with the model of the
  // version the test published for it (h, then the empty compensator, which concludes nothing).
  EXPECT_EQ(plant.writes, kTicks);
  EXPECT_TRUE(plant.in_order);
  EXPECT_EQ(wrong_version, 0U);
  EXPECT_EQ(compensated[0], kSwitch);
  EXPECT_EQ(compensated[1], 0U);
  EXPECT_EQ(ring.overflows(), kTicks - ring.capacity());  // the ring filled up and the tick went on
  const std::optional<Record> oldest = ring.try_pop();
  ASSERT_TRUE(oldest.has_value());
  EXPECT_EQ(oldest->tick, 0U);
  EXPECT_EQ(oldest->model_version, 1U);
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

// The runtime's report of its threads' real-time setup comes before tick 0 (RunObservers::
// realtime, on the caller's thread, no command written yet) and says what the kernel says: at
// tick 0 the fast thread reads its own policy, priority and affinity back (sched_getscheduler,
// sched_getparam, sched_getaffinity). As root the settings take; unprivileged they are refused,
// and the report must say so just the same. (The memory lock is the process's: ProcessSetup.)
class KernelViewPlant final : public PlantIo {
 public:
  explicit KernelViewPlant(PlantIo& inner) : inner_(inner) {}
  bool read_from_rt(std::uint64_t tick, control::SensorFrame& out) noexcept override {
    if (tick == 0) {
      policy = sched_getscheduler(0);
      sched_param p{};
      priority = sched_getparam(0, &p) == 0 ? p.sched_priority : -1;
      cpu_set_t cpus;
      CPU_ZERO(&cpus);
      only_cpu1 = sched_getaffinity(0, sizeof cpus, &cpus) == 0 && CPU_COUNT(&cpus) == 1 && CPU_ISSET(1, &cpus);
    }
    return inner_.read_from_rt(tick, out);
  }
  void write_from_rt(std::uint64_t tick, const control::Command& command) noexcept override {
    writes.fetch_add(1, std::memory_order_relaxed);
    inner_.write_from_rt(tick, command);
  }
  int policy = -1;
  int priority = -1;
  bool only_cpu1 = false;
  std::atomic<std::uint64_t> writes{0};

 private:
  PlantIo& inner_;
};

TEST(RealTime, TheThreadsSetupIsReportedBeforeTickZeroAsTheKernelSeesIt) {
  if (std::thread::hardware_concurrency() < 2) GTEST_SKIP() << "the 2-core layout needs CPU 1";
  Rig rig;
  KernelViewPlant plant(rig.plant);
  RuntimeConfig c = config(Mode::kRealtime, 300);
  c.threads = ThreadPlacement::two_core();
  c.threads.fast.lock_memory = false;  // not this test process's memory: ProcessSetup tests the lock
  c.safety.overruns_trip = 1'000'000;
  RunObservers<control::CompensationSample, fuzzy::RuleBase> observers;
  int reports = 0;
  std::uint64_t writes_before = 99;
  RealtimeReport seen;
  observers.realtime = [&](const RealtimeReport& r) {
    ++reports;
    writes_before = plant.writes.load(std::memory_order_relaxed);
    seen = r;
  };
  const Result r =
      run(plant, rig.setpoints, CompensationLaw(CompensationConfig{}), default_compensator(), c, observers);
  const std::string s = seen.summary();
  std::printf("  before tick 0 (%llu commands written):\n%s  the kernel at tick 0: policy %d, priority %d, %s\n",
              static_cast<unsigned long long>(writes_before), s.c_str(), plant.policy, plant.priority,
              plant.only_cpu1 ? "CPU 1 only" : "not CPU 1 alone");
  EXPECT_EQ(reports, 1);
  EXPECT_EQ(writes_before, 0U) << "the report came after a command";
  EXPECT_GT(plant.writes.load(), 0U);
  const bool fifo_reported = s.find("applied: fast thread: SCHED_FIFO priority 80") != std::string::npos &&
                             s.find("NOT applied: fast thread: SCHED_FIFO") == std::string::npos;
  EXPECT_EQ(fifo_reported, plant.policy == SCHED_FIFO && plant.priority == 80) << s;
  const bool pinned_reported = s.find("applied: fast thread: pinned to CPU 1") != std::string::npos &&
                               s.find("NOT applied: fast thread: CPU affinity") == std::string::npos;
  EXPECT_EQ(pinned_reported, plant.only_cpu1) << s;
  EXPECT_NE(s.find("learner thread: "), std::string::npos) << s;
  EXPECT_NE(s.find("telemetry thread: "), std::string::npos) << s;
  EXPECT_EQ(r.realtime.summary(), s) << "the result's report is the one handed on before tick 0";
}

// The real fast loop, in real-time mode with snapshots switching: a plant wrapper starts a
// counter on the fast thread at the first tick and reads it at the last.
class CountingPlant final : public PlantIo {
 public:
  CountingPlant(PlantIo& inner, std::uint64_t last_tick) : inner_(inner), last_(last_tick) {}
  bool read_from_rt(std::uint64_t tick, control::SensorFrame& out) noexcept override {
    if (tick >= 1 && !started_) {  // tick 0 may still be setting up the thread; tick 1 may be skipped
      guard_.emplace();
      started_ = true;
    }
    return inner_.read_from_rt(tick, out);
  }
  void write_from_rt(std::uint64_t tick, const control::Command& command) noexcept override {
    inner_.write_from_rt(tick, command);
    if (tick >= last_ && guard_) {  // the last tick, or the first after it run (an overrun may skip it)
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
  bool started_ = false;
  std::optional<test::AllocationGuard> guard_;
};

TEST(RealTime, TheRealTimeFastLoopMakesNoHeapCallAndTakesNoLock) {
  if (!test::AllocationGuard::available()) GTEST_SKIP() << "sanitizer builds replace the allocator";
  Rig rig;
  CountingPlant counting(rig.plant, 1998);
  const Result r = run(counting, rig.setpoints, CompensationLaw(CompensationConfig{}), default_compensator(),
                       config(Mode::kRealtime, 2000), [](const Record&) {});
  EXPECT_GT(r.stats.snapshots_applied, 5U);  // snapshots switched during the measured ticks
  EXPECT_EQ(counting.heap_calls_, 0U);
  EXPECT_EQ(counting.lock_calls_, 0U);
}

// The slow threads do not poll: in real time the learner and the telemetry thread sleep on their
// doorbells, which the fast thread rings once per batch (rt/doorbell.h). Polling, as they did
// (every 500 us and 200 us), they woke about 4 000 and 10 000 times in these 2 s; now once a
// batch, and every snapshot is still applied and every record still observed.
TEST(RealTime, TheSlowThreadsWakeOncePerBatchRatherThanPoll) {
  Rig rig;
  RuntimeConfig c = config(Mode::kRealtime, 2000);
  c.safety.overruns_trip = 1'000'000;  // a loaded VM overruns now and then: not what is tested
  std::uint64_t observed = 0;
  const Result r = run(rig.plant, rig.setpoints, CompensationLaw(CompensationConfig{}), default_compensator(), c,
                       [&observed](const Record& rec) { observed += rec.tick < 2000 ? 1 : 0; });
  const std::uint64_t batches = c.loop.ticks / c.schedule.batch_ticks;
  std::printf("  %llu batches: the learner woke %llu times, the telemetry thread %llu; %llu snapshots applied\n",
              static_cast<unsigned long long>(batches), static_cast<unsigned long long>(r.learner_wakeups),
              static_cast<unsigned long long>(r.telemetry_wakeups),
              static_cast<unsigned long long>(r.stats.snapshots_applied));
  EXPECT_GE(r.learner_wakeups, batches / 2) << "the learner never slept on its doorbell";
  // One per batch, one for the wait before tick 0, the end's, and the safe stop's ticks after
  // the run (one more batch at most); the telemetry thread's also one per tick with an axis
  // event (ticks skipped after an overrun, on a loaded machine).
  EXPECT_LE(r.learner_wakeups, batches + 4);
  EXPECT_LE(r.telemetry_wakeups, batches + 4 + r.events.size());
  EXPECT_EQ(r.publish_timeouts, 0U);
  EXPECT_EQ(r.snapshots_published, ActivationSchedule(c.schedule, c.loop.ticks).activations())
      << "the learner missed a batch";
  EXPECT_EQ(observed + r.telemetry_ring_overflows + r.stats.skipped_ticks, r.stats.ticks)
      << "a record the telemetry thread never saw";
}

// A tick 0 phased against a plant's samples (LoopConfig::start_ns) that the run's setup has
// already outlasted starts at the next instant of its phase: the instants that passed are
// counted in start_shift_periods, neither woken for nor recorded as one tick's latency (before,
// the first tick's wake-up "latency" was the whole setup, 64 ms to 1.3 s over DDS, and every
// instant since was skipped as an overrun).
TEST(RealTime, ATickZeroThatTheSetupOutlastedKeepsItsPhaseAndSkipsNoTick) {
  RuntimeConfig c = config(Mode::kRealtime, 300);
  c.safety.overruns_trip = 1'000'000;     // a loaded VM overruns now and then: not what is tested
  constexpr std::uint64_t kPassed = 250;  // periods of 1 ms already gone at the call
  c.loop.start_ns = rt::now_ns() - static_cast<std::int64_t>(kPassed) * c.loop.period_ns;
  const Result r = run_config(c);
  std::printf("  tick 0 came %llu periods after start_ns; wake-up max %.1f us, %llu ticks skipped\n",
              static_cast<unsigned long long>(r.stats.start_shift_periods),
              static_cast<double>(r.stats.wake_latency.max_ns()) / 1e3,
              static_cast<unsigned long long>(r.stats.skipped_ticks));
  EXPECT_GT(r.stats.start_shift_periods, kPassed);
  EXPECT_EQ(r.stats.ticks, c.loop.ticks);
  // Not a timing bound: the 250 ms that had passed are not in any tick's wake-up.
  EXPECT_LT(r.stats.wake_latency.max_ns(), static_cast<std::uint64_t>(kPassed) * 1'000'000ULL / 2);
  EXPECT_LT(r.stats.skipped_ticks, kPassed / 2);

  // start_ns still ahead: kept as it is.
  c.loop.start_ns = rt::now_ns() + 500 * c.loop.period_ns;  // the setup takes tens of ms
  const Result ahead = run_config(c);
  EXPECT_EQ(ahead.stats.start_shift_periods, 0U);
}

// The fast thread as the kernel counts it (getrusage, RUSAGE_THREAD) over 10^5 ticks at 10 kHz
// after 1 000 of warm-up, the learner and telemetry running: no page fault (its memory is all
// touched before; a fault is a stall of microseconds to milliseconds), and no voluntary context
// switch but the tick's sleep (a lock, a write, a blocking call would add one): at most one per
// tick's clock_nanosleep, plus one per involuntary switch (a sleep preempted on its way, on this
// kernel without PREEMPT_RT, may park again after it). A sleep whose timer fires before it parks
// switches nothing, and one to a deadline just passed (after an overrun) may still park: the
// sleeps to a deadline still ahead are printed, not bounded. Release only.
TEST(RealTime, TheFastThreadTakesNoPageFaultAndSwitchesOnlyToSleepOver1e5TicksAt10kHz) {
#if defined(EHLC_SANITIZED)
  GTEST_SKIP() << "the sanitizers' shadow memory and interceptors fault and switch on their own";
#endif
  constexpr std::int64_t kPeriodNs = 100'000;
  constexpr std::uint64_t kWarmup = 1'000;
  constexpr std::uint64_t kTicks = kWarmup + 100'000;
  Rig rig(kPeriodNs);
  RuntimeConfig c = config(Mode::kRealtime, kTicks, 2000);
  c.loop.period_ns = kPeriodNs;
  c.schedule.batch_ticks = 2000;
  c.safety.overruns_trip = 1'000'000;  // this VM overruns 100 us ticks now and then: not what is tested
  ThreadUsage usage;
  usage.warmup_ticks = kWarmup;
  c.test.fast_usage = &usage;
  const Result r = run(rig.plant, rig.setpoints, CompensationLaw(CompensationConfig{}), default_compensator(), c,
                       [](const Record&) {});
  ASSERT_TRUE(usage.measured);
  const std::int64_t minor = usage.at_end.minor_faults - usage.at_warmup.minor_faults;
  const std::int64_t major = usage.at_end.major_faults - usage.at_warmup.major_faults;
  const std::int64_t voluntary = usage.at_end.voluntary_switches - usage.at_warmup.voluntary_switches;
  const std::int64_t involuntary = usage.at_end.involuntary_switches - usage.at_warmup.involuntary_switches;
  std::printf(
      "  fast thread over %llu ticks (%llu skipped): %lld minor and %lld major faults, %lld voluntary switches "
      "for %llu sleeps, %lld involuntary; %llu snapshots applied, %llu overruns\n",
      static_cast<unsigned long long>(usage.ticks), static_cast<unsigned long long>(r.stats.skipped_ticks),
      static_cast<long long>(minor), static_cast<long long>(major), static_cast<long long>(voluntary),
      static_cast<unsigned long long>(usage.sleeps), static_cast<long long>(involuntary),
      static_cast<unsigned long long>(r.stats.snapshots_applied), static_cast<unsigned long long>(r.stats.overruns));
  EXPECT_LE(usage.ticks + r.stats.skipped_ticks, kTicks);
  EXPECT_GE(usage.ticks, (kTicks - kWarmup) / 2) << "most of the measured ticks were skipped";
  EXPECT_GT(r.stats.snapshots_applied, 20U) << "snapshots switched during the measured ticks";
  EXPECT_EQ(minor, 0);
  EXPECT_EQ(major, 0);
  EXPECT_LE(voluntary, static_cast<std::int64_t>(usage.ticks) + involuntary)
      << "a switch that was not the tick's sleep";
  EXPECT_GE(voluntary, static_cast<std::int64_t>(usage.sleeps) / 2) << "the sleeps did not park the thread";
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
