// The recorder's parts without DDS (io/nodes/recorder.h): telemetry back into tick records, the
// counts of a recording, what the runtime's result becomes, and the samples sorted into runs
// as the controller's topics deliver them (in order per topic, not across topics).
#include "ehlc/io/nodes/recorder.h"

#include <gtest/gtest.h>

#include <chrono>
#include <vector>

#include "ehlc/rt/command_hash.h"

namespace ehlc::io::dds {
namespace {

using namespace std::chrono_literals;

ehlc_ControllerTelemetry telemetry_at(std::uint64_t tick) {
  ehlc_ControllerTelemetry t{};
  t.actuator_id = 1;
  t.tick = tick;
  t.command_rad_s = 0.5 * static_cast<double>(tick);
  return t;
}

ehlc_RuleBaseInfo rule_base_at(std::uint64_t version, std::uint64_t activation_tick) {
  ehlc_RuleBaseInfo r{};
  r.version = version;
  r.activation_tick = activation_tick;
  return r;
}

ehlc_LoopStatistics statistics_at(std::uint64_t ticks, std::uint64_t overruns) {
  ehlc_LoopStatistics s{};
  s.ticks = ticks;
  s.overruns = overruns;
  return s;
}

RunInfo description_of(std::uint32_t index, std::uint32_t count) {
  RunInfo d;
  d.run_index = index;
  d.run_count = count;
  d.run_name = "run" + std::to_string(index);
  d.ticks = 100;
  return d;
}

std::vector<std::uint64_t> ticks_of(const RecordedRun& r) {
  std::vector<std::uint64_t> ticks;
  for (const CompensationRecord& s : r.samples) ticks.push_back(s.tick);
  return ticks;
}

TEST(Record, ATelemetrySampleIsTheTickRecordItWasMadeFrom) {
  ehlc_ControllerTelemetry t{};
  t.tick = 42;
  t.reference_m = 0.11;
  t.position_command_m = 0.12;
  t.position_m = 0.13;
  t.error_m = -0.02;
  t.velocity_m_s = 0.14;
  t.motor_speed_rad_s = 15.0;
  t.command_rad_s = 16.0;
  t.regulator_rad_s = 17.0;
  t.compensation_rad_s = -1.0;
  t.load_pressure_pa = 1.9e5;
  t.null_weight = 0.25;
  t.model_version = 3;
  t.asked_velocity_m_s = 0.15;
  const CompensationRecord r = to_record(t);
  EXPECT_EQ(r.tick, 42U);
  EXPECT_EQ(r.model_version, 3U);
  EXPECT_EQ(r.command.omega_ref_rad_s, 16.0);
  EXPECT_EQ(r.sample.y_ref_m, 0.11);
  EXPECT_EQ(r.sample.y_cmd_m, 0.12);
  EXPECT_EQ(r.sample.y_m, 0.13);
  EXPECT_EQ(r.sample.v_m_s, 0.14);
  EXPECT_EQ(r.sample.omega_rad_s, 15.0);
  EXPECT_EQ(r.sample.omega_ref_rad_s, 16.0);
  EXPECT_EQ(r.sample.omega_p_rad_s, 17.0);
  EXPECT_EQ(r.sample.omega_comp_rad_s, -1.0);
  EXPECT_EQ(r.sample.load_pressure_pa, 1.9e5);
  EXPECT_EQ(r.sample.null_weight, 0.25);
  EXPECT_EQ(r.sample.v_asked_m_s, 0.15);
}

TEST(Record, TheCountsFindTheStrideAndTheGaps) {
  std::vector<CompensationRecord> every;
  for (std::uint64_t t = 0; t < 10; ++t) every.push_back(to_record(telemetry_at(t)));
  SampleCounts c = count_samples(every, 10);
  EXPECT_EQ(c.samples, 10U);
  EXPECT_EQ(c.expected, 10U);
  EXPECT_EQ(c.gaps, 0U);
  EXPECT_EQ(c.stride, 1U);
  EXPECT_TRUE(c.every_tick());

  std::vector<CompensationRecord> decimated;  // every 10th of 95 ticks, 30 and 60 lost, 40 twice
  for (const std::uint64_t t : {0U, 10U, 20U, 40U, 40U, 50U, 70U, 80U, 90U}) {
    decimated.push_back(to_record(telemetry_at(t)));
  }
  decimated.push_back(to_record(telemetry_at(120)));  // beyond the run: not counted
  c = count_samples(decimated, 95);
  EXPECT_EQ(c.stride, 10U);
  EXPECT_EQ(c.expected, 10U);  // ticks 0, 10, ..., 90
  EXPECT_EQ(c.samples, 8U);
  EXPECT_EQ(c.gaps, 2U);
  EXPECT_FALSE(c.every_tick());

  const std::vector<CompensationRecord> one = {to_record(telemetry_at(0))};
  c = count_samples(one, 3);
  EXPECT_EQ(c.stride, 1U);
  EXPECT_EQ(c.gaps, 2U);
}

// The controller skipped ticks 20 and 30 apart (two overruns of one tick): the sample at 40 says
// 2 ticks were skipped since the one at 10, and the two samples missing are theirs, none lost.
// One skip of 12 ticks (50 to 61) explains the two samples it covers, not three; a gap that no
// skip explains is a loss (cli.Record.realtime failed on the first case under load).
TEST(Record, SkipsApartExplainASampleEachAndNoMore) {
  std::vector<CompensationRecord> s;
  for (const std::uint64_t t : {0U, 10U, 40U, 70U, 90U}) {
    ehlc_ControllerTelemetry m = telemetry_at(t);
    if (t == 40) m.skipped_before = 2;
    if (t == 70) m.skipped_before = 12;
    s.push_back(to_record(m));
  }
  const SampleCounts c = count_samples(s, 100);
  EXPECT_EQ(c.stride, 10U);
  EXPECT_EQ(c.expected, 10U);
  EXPECT_EQ(c.gaps, 5U);     // 20, 30, 50, 60, 80
  EXPECT_EQ(c.skipped, 4U);  // 20 and 30; 50 and 60
  EXPECT_EQ(c.lost, 1U);     // 80
}

TEST(Record, TheResultTellsWhatTheTopicsSay) {
  RecordedRun r;
  rt::CommandHash expected;
  for (std::uint64_t t = 0; t < 100; ++t) {
    r.samples.push_back(to_record(telemetry_at(t)));
    expected.add(0.5 * static_cast<double>(t));
  }
  // Versions 1 and 2 within the run, a refused batch (version 2 again), one after the end.
  r.rule_bases = {rule_base_at(1, 20), rule_base_at(2, 40), rule_base_at(2, 60), rule_base_at(3, 100)};
  r.statistics = statistics_at(100, 4);
  r.statistics->late_snapshots = 1;
  r.statistics->sensor_misses = 2;
  const fuzzy::RuleBase model({fuzzy::Partition::uniform("x", 0.0, 1.0, 2)}, "u");
  CompensationResult result = result_of(r, model, 100);
  EXPECT_EQ(result.command_hash, expected.value());
  EXPECT_EQ(result.snapshots_published, 4U);
  EXPECT_EQ(result.stats.snapshots_applied, 3U);
  EXPECT_EQ(result.snapshots_rejected, 1U);
  EXPECT_EQ(result.stats.late_snapshots, 1U);
  EXPECT_EQ(result.stats.overruns, 4U);
  EXPECT_EQ(result.stats.sensor_misses, 2U);

  r.samples.erase(r.samples.begin() + 50);  // a tick missing: no hash
  result = result_of(r, model, 100);
  EXPECT_EQ(result.command_hash, 0U);
}

TEST(Record, ARunTakesItsSamplesUntilItsStopAndTheDrain) {
  RunRouter router(200ms);
  const auto t0 = RunRouter::Clock::now();
  router.on_description(description_of(0, 1));
  router.on_event(ehlc_EVENT_START, 0, t0);
  for (std::uint64_t t = 0; t < 90; ++t) router.on_telemetry(telemetry_at(t));
  router.on_rule_base(rule_base_at(1, 50));
  router.on_statistics(statistics_at(50, 0));
  router.on_event(ehlc_EVENT_STOP, 0, t0 + 1s);
  for (std::uint64_t t = 90; t < 100; ++t) router.on_telemetry(telemetry_at(t));  // in flight
  router.on_statistics(statistics_at(100, 3));
  EXPECT_TRUE(router.take_ended(t0 + 1s + 100ms).empty());  // still draining
  const std::vector<RecordedRun> ended = router.take_ended(t0 + 1s + 200ms);
  ASSERT_EQ(ended.size(), 1U);
  const RecordedRun& r = ended[0];
  EXPECT_TRUE(r.stopped);
  ASSERT_TRUE(r.info);
  EXPECT_EQ(r.info->run_name, "run0");
  EXPECT_EQ(r.samples.size(), 100U);
  ASSERT_EQ(r.rule_bases.size(), 1U);
  ASSERT_TRUE(r.statistics);
  EXPECT_EQ(r.statistics->overruns, 3U);  // the last
  EXPECT_TRUE(router.take_all().empty());
}

TEST(Record, TheNextRunsSamplesGoToItWhicheverEventArrivesFirst) {
  RunRouter router(200ms);
  const auto t0 = RunRouter::Clock::now();
  router.on_description(description_of(0, 3));
  router.on_event(ehlc_EVENT_START, 0, t0);
  for (std::uint64_t t = 0; t < 80; ++t) router.on_telemetry(telemetry_at(t));
  router.on_event(ehlc_EVENT_STOP, 0, t0 + 1s);
  // Run 1 starts within run 0's drain: its start event comes before run 0's last samples.
  router.on_description(description_of(1, 3));
  router.on_event(ehlc_EVENT_START, 1, t0 + 1s + 10ms);
  for (std::uint64_t t = 80; t < 100; ++t) router.on_telemetry(telemetry_at(t));
  for (std::uint64_t t = 0; t < 30; ++t) router.on_telemetry(telemetry_at(t));
  router.on_event(ehlc_EVENT_STOP, 1, t0 + 1s + 50ms);
  // Run 2's first samples come before its start event.
  for (std::uint64_t t = 0; t < 5; ++t) router.on_telemetry(telemetry_at(t));
  router.on_description(description_of(2, 3));
  router.on_event(ehlc_EVENT_START, 2, t0 + 1s + 60ms);
  for (std::uint64_t t = 5; t < 10; ++t) router.on_telemetry(telemetry_at(t));

  const std::vector<RecordedRun> ended = router.take_ended(t0 + 2s);
  ASSERT_EQ(ended.size(), 2U);
  EXPECT_EQ(ended[0].run_index, 0U);
  EXPECT_EQ(ended[0].samples.size(), 100U);
  EXPECT_EQ(ended[0].samples.back().tick, 99U);
  EXPECT_EQ(ended[1].run_index, 1U);
  EXPECT_EQ(ended[1].samples.size(), 30U);
  EXPECT_EQ(ended[1].samples.front().tick, 0U);
  const std::vector<RecordedRun> open = router.take_all();
  ASSERT_EQ(open.size(), 1U);
  EXPECT_FALSE(open[0].stopped);
  std::vector<std::uint64_t> want;
  for (std::uint64_t t = 0; t < 10; ++t) want.push_back(t);
  EXPECT_EQ(ticks_of(open[0]), want);
}

TEST(Record, ARecorderThatJoinsLateGivesTheLiveRunItsSamples) {
  // The controller's event history replays at once: an earlier run's start and stop, then the
  // current run's start; only the current run's description is still held.
  RunRouter router(200ms);
  const auto t0 = RunRouter::Clock::now();
  router.on_description(description_of(1, 2));
  router.on_event(ehlc_EVENT_START, 0, t0);
  router.on_event(ehlc_EVENT_STOP, 0, t0);
  router.on_event(ehlc_EVENT_START, 1, t0);
  for (std::uint64_t t = 40; t < 60; ++t) router.on_telemetry(telemetry_at(t));
  router.on_rule_base(rule_base_at(3, 50));
  router.on_statistics(statistics_at(50, 0));
  router.on_event(ehlc_EVENT_STOP, 1, t0 + 1s);
  const std::vector<RecordedRun> ended = router.take_ended(t0 + 2s);
  ASSERT_EQ(ended.size(), 2U);
  EXPECT_FALSE(ended[0].info);  // run 0: nothing of it arrived
  EXPECT_TRUE(ended[0].samples.empty());
  EXPECT_EQ(ended[1].run_index, 1U);
  ASSERT_TRUE(ended[1].info);
  EXPECT_EQ(ended[1].samples.size(), 20U);
  EXPECT_EQ(ended[1].rule_bases.size(), 1U);
  EXPECT_TRUE(ended[1].statistics);
}

TEST(Record, AStartWithoutAStopCutsTheOpenRunShort) {
  RunRouter router(200ms);
  const auto t0 = RunRouter::Clock::now();
  router.on_event(ehlc_EVENT_START, 0, t0);
  for (std::uint64_t t = 0; t < 10; ++t) router.on_telemetry(telemetry_at(t));
  router.on_event(ehlc_EVENT_START, 0, t0 + 1s);  // the controller started again
  for (std::uint64_t t = 0; t < 4; ++t) router.on_telemetry(telemetry_at(t));
  const std::vector<RecordedRun> ended = router.take_ended(t0 + 2s);
  ASSERT_EQ(ended.size(), 1U);
  EXPECT_FALSE(ended[0].stopped);
  EXPECT_EQ(ended[0].samples.size(), 10U);
  const std::vector<RecordedRun> open = router.take_all();
  ASSERT_EQ(open.size(), 1U);
  EXPECT_EQ(open[0].samples.size(), 4U);
}

}  // namespace
}  // namespace ehlc::io::dds
