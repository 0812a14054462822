// `ehlc echo`: each type's line and JSON object (without DDS), every member of every type of
// the table shown by its IDL name (checked against the type objects the generated code
// carries), the selection of samples, and the echo of a child process's writers: one axis of
// two on a volatile topic, the history of transient-local ones with their strings.
#include "ehlc/io/nodes/echo.h"

#include <dds/dds.h>
// Cyclone's type library (installed with it): ddsi_typewrap.h needs ddsi_xqos.h first.
#include <dds/ddsi/ddsi_xqos.h>

#include <dds/ddsi/ddsi_typelib.h>
#include <dds/ddsi/ddsi_xt_impl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/prctl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "../dds/child_guard.h"
#include "ehlc.h"
#include "ehlc/io/dds/api.h"
#include "ehlc/io/dds/topics.h"

namespace ehlc::io::dds::echo_test {
namespace {

using namespace std::chrono_literals;
using nlohmann::ordered_json;

constexpr dds_domainid_t kDomain = EHLC_TEST_DDS_DOMAIN + 4;  // 65 (tests/CMakeLists.txt)

const std::function<bool()> kNever = [] { return false; };

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<std::string> names_of(const std::vector<Member>& members) {
  std::vector<std::string> names;
  for (const Member& m : members) names.emplace_back(m.name);
  return names;
}

// ---- the formatting, without DDS

TEST(DdsEcho, AStateSampleIsOneLineOfMembersWithTheirUnits) {
  ehlc_ActuatorState s{};
  s.actuator_id = 1;
  s.sequence_number = 7;
  s.plant_time_ns = -7'000'000;
  s.position_m = 0.125;
  s.velocity_m_s = -0.031;
  s.motor_speed_rad_s = 42.5;
  s.load_pressure_pa = 1.5e6;
  s.accumulator_pa = std::numeric_limits<double>::quiet_NaN();
  s.temperature_c = 25.0;
  s.valid = ehlc_SIGNAL_POSITION | ehlc_SIGNAL_VELOCITY | ehlc_SIGNAL_MOTOR_SPEED | ehlc_SIGNAL_LOAD_PRESSURE;
  s.drive = ehlc_DRIVE_HELD;
  EXPECT_EQ(format_line(s, false),
            "actuator_id=1 sequence_number=7 plant_time_ns=-7000000 position_m=0.125 velocity_m_s=-0.031 "
            "motor_speed_rad_s=42.5 load_pressure_pa=1500000 accumulator_pa=nan temperature_c=25 valid=15 drive=1");
  const std::string line = format_line(s, true);
  EXPECT_EQ(line.find('\n'), std::string::npos);
  const ordered_json j = ordered_json::parse(line);
  EXPECT_EQ(j["actuator_id"], 1);
  EXPECT_EQ(j["plant_time_ns"], -7'000'000);
  EXPECT_EQ(j["position_m"], 0.125);
  EXPECT_TRUE(j["accumulator_pa"].is_null()) << "JSON has no NaN";
  EXPECT_EQ(j["valid"], 15);
  EXPECT_EQ(j.begin().key(), "actuator_id");  // in the order of the IDL
  EXPECT_EQ(j["drive"], 1);
  EXPECT_EQ((--j.end()).key(), "drive");
}

TEST(DdsEcho, ACommandShowsItsModeByName) {
  ehlc_ActuatorCommand c{};
  c.actuator_id = 2;
  c.sequence_number = 40;
  c.state_sequence = 41;
  c.controller_time_ns = 123'456'789;
  c.motor_speed_rad_s = -3.25;
  c.mode = ehlc_COMMAND_BRAKE;
  EXPECT_EQ(format_line(c, false),
            "actuator_id=2 sequence_number=40 state_sequence=41 controller_time_ns=123456789 motor_speed_rad_s=-3.25 "
            "mode=COMMAND_BRAKE");
  EXPECT_EQ(to_json(c)["mode"], "COMMAND_BRAKE");
  c.mode = static_cast<ehlc_CommandMode>(3);  // a newer writer's mode: its number
  EXPECT_EQ(to_json(c)["mode"], 3);
  EXPECT_NE(format_line(c, false).find(" mode=3"), std::string::npos);
}

TEST(DdsEcho, ASetpointShowsItsFlags) {
  ehlc_Setpoint p{};
  p.actuator_id = 3;
  p.sequence_number = 9;
  p.position_m = 0.2;
  p.has_velocity = true;
  p.velocity_m_s = 0.05;
  p.has_acceleration = false;
  p.acceleration_m_s2 = std::numeric_limits<double>::infinity();
  p.apply_tick = 1500;
  EXPECT_EQ(format_line(p, false),
            "actuator_id=3 sequence_number=9 position_m=0.2 has_velocity=true velocity_m_s=0.05 "
            "has_acceleration=false acceleration_m_s2=inf apply_tick=1500");
  const ordered_json j = to_json(p);
  EXPECT_EQ(j["has_velocity"], true);
  EXPECT_TRUE(j["acceleration_m_s2"].is_null());
}

TEST(DdsEcho, TelemetryShowsEveryColumn) {
  ehlc_ControllerTelemetry t{};
  t.actuator_id = 1;
  t.tick = 1000;
  t.time_s = 1.0;
  t.reference_m = 0.1;
  t.position_command_m = 0.11;
  t.position_m = 0.099;
  t.error_m = 0.001;
  t.velocity_m_s = 0.02;
  t.motor_speed_rad_s = 30.0;
  t.command_rad_s = 31.5;
  t.regulator_rad_s = 20.0;
  t.compensation_rad_s = 11.5;
  t.load_pressure_pa = 2e5;
  t.null_weight = 0.25;
  t.model_version = 4;
  t.axis_state = ehlc_AXIS_STOPPING;
  t.command_mode = ehlc_COMMAND_HOLD;
  t.skipped_before = 2;
  t.asked_velocity_m_s = 0.025;
  EXPECT_EQ(
      format_line(t, false),
      "actuator_id=1 tick=1000 time_s=1 reference_m=0.1 position_command_m=0.11 position_m=0.099 error_m=0.001 "
      "velocity_m_s=0.02 motor_speed_rad_s=30 command_rad_s=31.5 regulator_rad_s=20 compensation_rad_s=11.5 "
      "load_pressure_pa=200000 null_weight=0.25 model_version=4 axis_state=AXIS_STOPPING command_mode=COMMAND_HOLD "
      "skipped_before=2 asked_velocity_m_s=0.025");
  EXPECT_EQ(to_json(t)["model_version"], 4);
  EXPECT_EQ(to_json(t)["axis_state"], "AXIS_STOPPING");
  EXPECT_EQ(to_json(t)["error_m"], 0.001);
}

TEST(DdsEcho, LoopStatisticsShowEveryFigure) {
  ehlc_LoopStatistics l{};
  l.actuator_id = 1;
  l.ticks = 5000;
  l.interval_s = 1.0;
  l.wake_latency_p50_s = 2e-6;
  l.wake_latency_p99_s = 1.5e-5;
  l.wake_latency_max_s = 4e-5;
  l.compute_p50_s = 1e-6;
  l.compute_p99_s = 3e-6;
  l.compute_max_s = 9e-6;
  l.overruns = 1;
  l.late_snapshots = 2;
  l.sensor_misses = 3;
  l.ring_overflows = 0;
  l.heap_in_use_bytes = 123456;
  l.heap_system_bytes = 16777216;
  EXPECT_EQ(format_line(l, false),
            "actuator_id=1 ticks=5000 interval_s=1 wake_latency_p50_s=2e-06 wake_latency_p99_s=1.5e-05 "
            "wake_latency_max_s=4e-05 compute_p50_s=1e-06 compute_p99_s=3e-06 compute_max_s=9e-06 overruns=1 "
            "late_snapshots=2 sensor_misses=3 ring_overflows=0 heap_in_use_bytes=123456 heap_system_bytes=16777216");
  EXPECT_EQ(to_json(l)["wake_latency_p99_s"], 1.5e-5);
  EXPECT_EQ(to_json(l)["heap_in_use_bytes"], 123456);
}

TEST(DdsEcho, ARuleBaseVersionShowsItsCounts) {
  ehlc_RuleBaseInfo r{};
  r.actuator_id = 1;
  r.version = 12;
  r.activation_tick = 24000;
  r.cells = 3375;
  r.null_rules = 100;
  r.rules_changed = 17;
  EXPECT_EQ(format_line(r, false),
            "actuator_id=1 version=12 activation_tick=24000 cells=3375 null_rules=100 rules_changed=17");
  EXPECT_EQ(to_json(r)["cells"], 3375);
}

TEST(DdsEcho, TheScenarioTextIsItsLengthAndHashInALineAndInFullInJson) {
  std::string scenario = "a";
  std::string name = "fig23-25";
  std::string run = "learning";
  ehlc_RunDescription d{};
  d.actuator_id = 1;
  d.role = ehlc_ROLE_PLANT;
  d.run_index = 1;
  d.run_count = 2;
  d.scenario_name = name.data();
  d.run_name = run.data();
  d.scenario_text = scenario.data();
  d.scenario_hash = 12638187200555641996ULL;  // FNV-1a 64 of "a"
  d.time_scale = 0.1;
  d.parameter_hash = 5;
  d.seed = 42;
  d.period_ns = 1'000'000;
  d.substep_s = 1e-4;
  d.ticks = 20000;
  d.initial_position_m = 0.05;
  d.timing = ehlc_TIMING_REALTIME;
  EXPECT_EQ(format_line(d, false),
            "actuator_id=1 role=1 run_index=1 run_count=2 scenario_name=\"fig23-25\" run_name=\"learning\" "
            "scenario_text=<1 bytes, fnv1a 12638187200555641996> scenario_hash=12638187200555641996 time_scale=0.1 "
            "parameter_hash=5 seed=42 period_ns=1000000 substep_s=0.0001 ticks=20000 initial_position_m=0.05 "
            "timing=TIMING_REALTIME");

  scenario = "[scenario]\nname = \"fig23-25\"\n" + std::string(5000, '#') + "\n";
  d.scenario_text = scenario.data();
  const std::string line = format_line(d, false);
  EXPECT_NE(line.find(" scenario_text=<" + std::to_string(scenario.size()) + " bytes, fnv1a "), std::string::npos)
      << line;
  EXPECT_EQ(line.find('#'), std::string::npos) << "the text itself is not in the line";
  const std::string json_line = format_line(d, true);
  EXPECT_EQ(json_line.find('\n'), std::string::npos);
  const ordered_json j = ordered_json::parse(json_line);
  EXPECT_EQ(j["scenario_text"], scenario);
  EXPECT_EQ(j["scenario_name"], "fig23-25");
  EXPECT_EQ(j["timing"], "TIMING_REALTIME");

  // Cyclone gives no string as null: empty.
  const ehlc_RunDescription none{};
  EXPECT_NE(format_line(none, false)
                .find(" scenario_name=\"\" run_name=\"\" "
                      "scenario_text=<0 bytes, fnv1a 14695981039346656037> "),
            std::string::npos);
  EXPECT_EQ(to_json(none)["scenario_text"], "");
}

TEST(DdsEcho, AnEventTextIsQuotedAndEscapedOrSummarisedWhenLong) {
  std::string text = "trip: |y_ref - y| > 0.01 m\n\"twice\"";
  ehlc_Event e{};
  e.actuator_id = 2;
  e.sequence_number = 3;
  e.time_ns = 99;
  e.kind = ehlc_EVENT_TRIP;
  e.role = ehlc_ROLE_CONTROLLER;
  e.run_index = 0;
  e.text = text.data();
  EXPECT_EQ(format_line(e, false),
            "actuator_id=2 sequence_number=3 time_ns=99 kind=EVENT_TRIP role=0 run_index=0 "
            "text=\"trip: |y_ref - y| > 0.01 m\\n\\\"twice\\\"\"");
  EXPECT_EQ(ordered_json::parse(format_line(e, true))["text"], text);

  text.assign(kLongestEchoedString + 1, 'x');
  e.text = text.data();
  EXPECT_NE(format_line(e, false).find(" text=<121 bytes, fnv1a "), std::string::npos);
  EXPECT_EQ(to_json(e)["text"], text);

  text = "caf\xc3";  // cut in the middle of a UTF-8 sequence: replaced, not thrown
  e.text = text.data();
  EXPECT_NO_THROW((void)format_line(e, false));
  EXPECT_TRUE(ordered_json::parse(format_line(e, true)).is_object());
}

TEST(DdsEcho, TheSelectionFiltersTheAxisThenTakesEveryKthUpToTheCount) {
  EchoOptions o;
  o.actuator = 1;
  o.every = 2;
  o.count = 3;
  EchoSelection s(o);
  std::vector<int> printed;
  for (int i = 0; i < 20; ++i) {
    const auto axis = static_cast<std::uint16_t>(1 + i % 2);  // 1, 2, 1, 2...
    if (s.admit(axis)) printed.push_back(i);
  }
  // Axis 1 arrives at 0, 2, 4...; of those the first of every two: 0, 4, 8; then the count.
  EXPECT_EQ(printed, (std::vector<int>{0, 4, 8}));
  EXPECT_TRUE(s.done());
  EXPECT_EQ(s.printed(), 3U);

  EchoSelection all{EchoOptions{}};
  for (int i = 0; i < 100; ++i) EXPECT_TRUE(all.admit(static_cast<std::uint16_t>(i)));
  EXPECT_FALSE(all.done());
}

TEST(DdsEcho, AnUnknownTopicIsRefusedWithTheKnownOnes) {
  std::ostringstream out;
  try {
    (void)echo("ehlc_state", EchoOptions{}, out, kNever);
    FAIL() << "an unknown topic was accepted";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("no topic 'ehlc_state'"), std::string::npos) << what;
    for (const TopicSpec& t : topics()) EXPECT_NE(what.find(t.name), std::string::npos) << what;
  }
}

// ---- every member of every type, as idlc compiled the IDL

// The member names of the complete type object of `topic`'s type, as this process registered it.
std::vector<std::string> idl_members(dds_entity_t participant, const Entity& topic) {
  dds_typeinfo_t* info = nullptr;
  (void)check(dds_get_typeinfo(topic.get(), &info), "dds_get_typeinfo");
  std::vector<std::string> names;
  dds_typeobj_t* obj = nullptr;
  const ddsi_typeid_t* id = ddsi_typeinfo_complete_typeid(info);
  if (id != nullptr && dds_get_typeobj(participant, id, 0, &obj) == DDS_RETCODE_OK) {
    const DDS_XTypes_TypeObject& x = obj->x;
    if (x._d == DDS_XTypes_EK_COMPLETE && x._u.complete._d == DDS_XTypes_TK_STRUCTURE) {
      const DDS_XTypes_CompleteStructMemberSeq& m = x._u.complete._u.struct_type.member_seq;
      for (std::uint32_t i = 0; i < m._length; ++i) names.emplace_back(m._buffer[i].detail.name);
    }
    (void)dds_free_typeobj(obj);
  }
  (void)dds_free_typeinfo(info);
  return names;
}

template <typename T>
void expect_every_member(dds_entity_t participant, const std::string& name) {
  const TopicSpec& spec = topic(name);
  Qos qos;
  apply(spec.qos, qos);
  const Entity t = make_topic(participant, *spec.type, spec.name, qos);
  const std::vector<std::string> idl = idl_members(participant, t);
  EXPECT_FALSE(idl.empty()) << name << ": no type object";
  EXPECT_EQ(names_of(members(T{})), idl) << name << ": nodes/src/echo.cpp's members() and idl/ehlc.idl differ";
}

TEST(DdsEcho, EveryMemberOfEveryTopicTypeIsShownByItsIdlName) {
  const Participant participant = make_participant(kDomain);
  expect_every_member<ehlc_ActuatorState>(participant.get(), "ehlc_actuator_state");
  expect_every_member<ehlc_ActuatorCommand>(participant.get(), "ehlc_actuator_command");
  expect_every_member<ehlc_Setpoint>(participant.get(), "ehlc_setpoint");
  expect_every_member<ehlc_ControllerTelemetry>(participant.get(), "ehlc_telemetry");
  expect_every_member<ehlc_LoopStatistics>(participant.get(), "ehlc_loop_statistics");
  expect_every_member<ehlc_RuleBaseInfo>(participant.get(), "ehlc_rule_base");
  expect_every_member<ehlc_RunDescription>(participant.get(), "ehlc_run");
  expect_every_member<ehlc_Event>(participant.get(), "ehlc_event");
  expect_every_member<ehlc_AxisRequest>(participant.get(), "ehlc_axis_request");
}

// ---- echo over DDS

TEST(DdsEcho, EveryTopicCanBeEchoedAndTheTimeLimitEndsIt) {
  EchoOptions o;
  o.domain = kDomain;
  o.max_seconds = 0.2;
  for (const TopicSpec& t : topics()) {
    std::ostringstream out;
    const auto start = std::chrono::steady_clock::now();
    EXPECT_EQ(echo(t.name, o, out, kNever), 0U) << t.name;
    EXPECT_LT(std::chrono::steady_clock::now() - start, 10s) << t.name;
    EXPECT_EQ(out.str(), "") << t.name;
  }
  o.max_seconds = 0.0;
  std::ostringstream out;
  EXPECT_EQ(echo("ehlc_event", o, out, [] { return true; }), 0U) << "a stop request ends an unlimited echo";
}

ehlc_ActuatorState state(std::uint16_t axis, std::uint64_t sequence) {
  ehlc_ActuatorState s{};
  s.actuator_id = axis;
  s.sequence_number = sequence;
  s.position_m = 0.001 * static_cast<double>(sequence);
  s.valid = ehlc_SIGNAL_POSITION;
  return s;
}

std::string big_scenario() {
  std::string s = "[scenario]\nname = \"echo-test\"\n";
  while (s.size() < 10000) s += "# a scenario file is a few kilobytes of TOML\n";
  return s;
}

std::uint64_t fnv1a(const std::string& s) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const char c : s) h = (h ^ static_cast<unsigned char>(c)) * 0x100000001b3ULL;
  return h;
}

// A writer of topic `name` with the table's QoS, and its topic.
template <typename T>
class TableWriter {
 public:
  TableWriter(dds_entity_t participant, const char* name)
      : topic_(make_topic(participant, *topic(name).type, name, table_qos(name))),
        writer_(participant, topic_, qos_, name) {}
  void write(const T& sample) { writer_.write(sample); }

 private:
  // The table's QoS; a transient-local writer also keeps the table's depth for late joiners
  // (apply() leaves Cyclone's default of one sample per instance there).
  const Qos& table_qos(const char* name) {
    const TopicQos& q = topic(name).qos;
    apply(q, qos_);
    if (q.transient_local) qos_.late_joiner_depth(q.depth);
    return qos_;
  }
  Qos qos_;  // declared first: the topic's and the writer's
  Entity topic_;
  Writer<T> writer_;
};

// The child: three events per axis and a run description, then the states of axes 1 and 2
// every 5 ms, all with the table's QoS, until its parent kills it.
[[noreturn]] void publish_until_killed() {
  (void)prctl(PR_SET_PDEATHSIG, SIGKILL);
  try {
    const Participant participant = make_participant(kDomain);
    TableWriter<ehlc_ActuatorState> states(participant.get(), "ehlc_actuator_state");
    TableWriter<ehlc_Event> events(participant.get(), "ehlc_event");
    TableWriter<ehlc_RunDescription> runs(participant.get(), "ehlc_run");
    for (const std::uint16_t axis : {std::uint16_t{1}, std::uint16_t{2}}) {
      for (std::uint64_t k = 0; k < 3; ++k) {
        std::string text = "axis " + std::to_string(axis) + " event " + std::to_string(k);
        ehlc_Event e{};
        e.actuator_id = axis;
        e.sequence_number = k;
        e.kind = ehlc_EVENT_WARNING;
        e.text = text.data();
        events.write(e);
      }
    }
    std::string scenario = big_scenario();
    std::string name = "echo-test";
    std::string run = "learning";
    ehlc_RunDescription d{};
    d.actuator_id = 1;
    d.scenario_name = name.data();
    d.run_name = run.data();
    d.scenario_text = scenario.data();
    d.scenario_hash = fnv1a(scenario);
    runs.write(d);
    for (std::uint64_t k = 0; k < 6000; ++k) {  // 30 s
      states.write(state(1, k));
      states.write(state(2, k));
      std::this_thread::sleep_for(5ms);
    }
  } catch (...) {
    _exit(2);
  }
  _exit(0);
}

TEST(DdsEcho, OnlyTheChosenAxisIsEchoed) {
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) publish_until_killed();
  const test::ChildGuard guard(child);

  EchoOptions o;
  o.domain = kDomain;
  o.actuator = 1;
  o.count = 5;
  o.max_seconds = 20.0;
  std::ostringstream out;
  ASSERT_EQ(echo("ehlc_actuator_state", o, out, kNever), 5U) << out.str();
  const std::vector<std::string> lines = lines_of(out.str());
  ASSERT_EQ(lines.size(), 5U) << out.str();
  long long previous = -1;
  for (const std::string& line : lines) {
    EXPECT_EQ(line.rfind("actuator_id=1 sequence_number=", 0), 0U) << line;
    const long long sequence = std::stoll(line.substr(line.find('=', 14) + 1));
    EXPECT_GT(sequence, previous) << line;
    previous = sequence;
  }

  o.actuator.reset();  // every axis, as JSON
  o.count = 20;
  o.json = true;
  std::ostringstream both;
  ASSERT_EQ(echo("ehlc_actuator_state", o, both, kNever), 20U);
  std::vector<int> axes;
  for (const std::string& line : lines_of(both.str()))
    axes.push_back(ordered_json::parse(line)["actuator_id"].get<int>());
  EXPECT_NE(std::find(axes.begin(), axes.end(), 1), axes.end());
  EXPECT_NE(std::find(axes.begin(), axes.end(), 2), axes.end());
}

TEST(DdsEcho, ATransientLocalTopicReplaysItsHistoryWithItsStrings) {
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) publish_until_killed();
  const test::ChildGuard guard(child);

  EchoOptions o;
  o.domain = kDomain;
  o.actuator = 2;
  o.count = 3;
  o.max_seconds = 20.0;
  o.json = true;
  std::ostringstream events;
  ASSERT_EQ(echo("ehlc_event", o, events, kNever), 3U) << events.str();
  const std::vector<std::string> lines = lines_of(events.str());
  ASSERT_EQ(lines.size(), 3U);
  for (std::size_t k = 0; k < lines.size(); ++k) {
    const ordered_json e = ordered_json::parse(lines[k]);
    EXPECT_EQ(e["actuator_id"], 2);
    EXPECT_EQ(e["kind"], "EVENT_WARNING");
    EXPECT_EQ(e["text"], "axis 2 event " + std::to_string(k));
  }

  o.actuator.reset();
  o.count = 1;
  std::ostringstream run_json;
  ASSERT_EQ(echo("ehlc_run", o, run_json, kNever), 1U);
  const ordered_json run = ordered_json::parse(run_json.str());
  EXPECT_EQ(run["scenario_text"], big_scenario());
  EXPECT_EQ(run["run_name"], "learning");

  o.json = false;
  std::ostringstream run_line;
  ASSERT_EQ(echo("ehlc_run", o, run_line, kNever), 1U);
  const std::string hash = std::to_string(fnv1a(big_scenario()));
  EXPECT_NE(run_line.str().find(" scenario_text=<" + std::to_string(big_scenario().size()) + " bytes, fnv1a " + hash +
                                "> scenario_hash=" + hash + " "),
            std::string::npos)
      << run_line.str();
}

}  // namespace
}  // namespace ehlc::io::dds::echo_test
