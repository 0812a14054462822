// The topic types and the C++ face over Cyclone DDS, on loopback: a state sample written and
// read back field for field, samples keyed by actuator, and a failed call named in its error.
// Each test binary runs on its own domain id (tests/CMakeLists.txt) with the shipped loopback
// configuration and a discovery tag of its own, so parallel presets on one host never meet.
#include "ehlc/io/dds/api.h"

#include <gtest/gtest.h>
#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "ehlc.h"
#include "ehlc/io/nodes/controller_node.h"

namespace ehlc::io::dds {
namespace {

using namespace std::chrono_literals;

// The loopback configuration and a tag no other run shares, before any participant exists.
class LoopbackEnvironment : public ::testing::Environment {
 public:
  void SetUp() override {
    const std::string uri = std::string("file://") + EHLC_SOURCE_DIR + "/io/dds/loopback.xml";
    ASSERT_EQ(setenv("CYCLONEDDS_URI", uri.c_str(), 1), 0);
    const std::string tag = "ehlc-test-" + std::to_string(getpid());
    ASSERT_EQ(setenv("EHLC_DDS_TAG", tag.c_str(), 1), 0);
  }
};
const auto* const kEnvironment = ::testing::AddGlobalTestEnvironment(new LoopbackEnvironment);

constexpr dds_domainid_t kDomain = EHLC_TEST_DDS_DOMAIN;

template <typename T>
bool wait_matched(const Writer<T>& w, std::chrono::milliseconds timeout = 5000ms) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < until) {
    if (w.readers() > 0) return true;
    std::this_thread::sleep_for(5ms);
  }
  return false;
}

template <typename T>
std::vector<T> take_until(Reader<T>& reader, std::size_t count, std::chrono::milliseconds timeout = 5000ms) {
  std::vector<T> got;
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (got.size() < count && std::chrono::steady_clock::now() < until) {
    if (auto s = reader.take()) {
      got.push_back(*s);
    } else {
      std::this_thread::sleep_for(1ms);
    }
  }
  return got;
}

ehlc_ActuatorState state(std::uint16_t actuator, std::uint64_t sequence) {
  ehlc_ActuatorState s{};
  s.actuator_id = actuator;
  s.sequence_number = sequence;
  s.plant_time_ns = static_cast<std::int64_t>(sequence) * 1'000'000;
  s.position_m = 0.125 + 1e-3 * static_cast<double>(sequence);
  s.velocity_m_s = -0.031;
  s.motor_speed_rad_s = 42.5;
  s.load_pressure_pa = 1.5e6;
  s.accumulator_pa = 4.0e6;
  s.temperature_c = 25.0;
  s.valid = ehlc_SIGNAL_POSITION | ehlc_SIGNAL_VELOCITY | ehlc_SIGNAL_MOTOR_SPEED | ehlc_SIGNAL_LOAD_PRESSURE;
  return s;
}

TEST(DdsLoopback, AStateSampleArrivesFieldForField) {
  const Participant writer_side = make_participant(kDomain);
  const Participant reader_side = make_participant(kDomain);
  Qos qos;
  qos.reliable().keep_last(16);
  const Entity wt = make_topic(writer_side.get(), ehlc_ActuatorState_desc, "ehlc_actuator_state", qos);
  const Entity rt = make_topic(reader_side.get(), ehlc_ActuatorState_desc, "ehlc_actuator_state", qos);
  Writer<ehlc_ActuatorState> writer(writer_side.get(), wt, qos, "ehlc_actuator_state");
  Reader<ehlc_ActuatorState> reader(reader_side.get(), rt, qos, "ehlc_actuator_state");
  ASSERT_TRUE(wait_matched(writer)) << "the writer never matched the reader";
  for (std::uint64_t k = 0; k < 10; ++k) writer.write(state(1, k));
  const std::vector<ehlc_ActuatorState> got = take_until(reader, 10);
  ASSERT_EQ(got.size(), 10U);
  for (std::uint64_t k = 0; k < 10; ++k) {
    const ehlc_ActuatorState want = state(1, k);
    EXPECT_EQ(got[k].sequence_number, k);
    EXPECT_EQ(got[k].plant_time_ns, want.plant_time_ns);
    EXPECT_EQ(got[k].position_m, want.position_m);
    EXPECT_EQ(got[k].velocity_m_s, want.velocity_m_s);
    EXPECT_EQ(got[k].motor_speed_rad_s, want.motor_speed_rad_s);
    EXPECT_EQ(got[k].load_pressure_pa, want.load_pressure_pa);
    EXPECT_EQ(got[k].accumulator_pa, want.accumulator_pa);
    EXPECT_EQ(got[k].temperature_c, want.temperature_c);
    EXPECT_EQ(got[k].valid, want.valid);
  }
}

TEST(DdsLoopback, SamplesAreKeyedByActuator) {
  const Participant participant = make_participant(kDomain);
  Qos qos;
  qos.reliable().keep_last(1);  // one sample per instance: one per actuator
  const Entity topic = make_topic(participant.get(), ehlc_ActuatorCommand_desc, "ehlc_actuator_command", qos);
  Writer<ehlc_ActuatorCommand> writer(participant.get(), topic, qos, "ehlc_actuator_command");
  Reader<ehlc_ActuatorCommand> reader(participant.get(), topic, qos, "ehlc_actuator_command");
  ASSERT_TRUE(wait_matched(writer));
  for (std::uint64_t k = 0; k < 5; ++k) {
    for (const std::uint16_t axis : {std::uint16_t{1}, std::uint16_t{2}}) {
      ehlc_ActuatorCommand c{};
      c.actuator_id = axis;
      c.state_sequence = k;
      c.motor_speed_rad_s = 10.0 * axis + static_cast<double>(k);
      c.mode = ehlc_COMMAND_HOLD;
      writer.write(c);
    }
  }
  std::vector<ehlc_ActuatorCommand> got = take_until(reader, 2);
  ASSERT_EQ(got.size(), 2U);
  EXPECT_FALSE(reader.take());  // keep-last 1 per key: the older commands of each axis are gone
  if (got[0].actuator_id > got[1].actuator_id) std::swap(got[0], got[1]);
  EXPECT_EQ(got[0].actuator_id, 1);
  EXPECT_EQ(got[0].state_sequence, 4U);
  EXPECT_EQ(got[0].motor_speed_rad_s, 14.0);
  EXPECT_EQ(got[1].actuator_id, 2);
  EXPECT_EQ(got[1].motor_speed_rad_s, 24.0);
  EXPECT_EQ(got[1].mode, ehlc_COMMAND_HOLD);
}

// Without CYCLONEDDS_URI the compiled-in loopback configuration runs the domain (in a child,
// so that this process's environment and domains stay as they are).
TEST(DdsLoopback, WithoutAConfigurationTheDomainRunsOnLoopback) {
  const std::string config = loopback_configuration();
  EXPECT_NE(config.find("<NetworkInterface name=\"lo\"/>"), std::string::npos);
  EXPECT_NE(config.find("<AllowMulticast>false</AllowMulticast>"), std::string::npos);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    (void)unsetenv("CYCLONEDDS_URI");
    try {
      const Participant p = make_participant(kDomain);
      _exit(p.on_loopback_default() ? 0 : 3);
    } catch (...) {
      _exit(2);
    }
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "2: no participant; 3: not on the loopback default";
  const Participant configured = make_participant(kDomain);
  EXPECT_FALSE(configured.on_loopback_default()) << "CYCLONEDDS_URI is set here: it configures the domain";
}

// The controller's receive threads (`--rt`): Cyclone's "recv" and "recvUC" of a participant
// rise to SCHED_FIFO, as the kernel reports them thread by thread; without the privilege the
// refusal is named. Each state comes through them: at normal priority, under load, states came
// 50 ms late and tripped the axis at 10 kHz (ehlc bench latency --dds).
TEST(DdsLoopback, TheReceiveThreadsRiseToSchedFifoAsTheKernelSeesThem) {
  const Participant p = make_node_participant(kDomain);
  const rt::RealtimeReport r = raise_receive_threads(60);
  for (const std::string& a : r.applied) std::printf("  applied: %s\n", a.c_str());
  for (const std::string& n : r.not_applied) std::printf("  not applied: %s\n", n.c_str());
  if (geteuid() != 0) {
    ASSERT_FALSE(r.not_applied.empty());
    EXPECT_NE(r.not_applied.front().find("recv"), std::string::npos) << r.not_applied.front();
    return;
  }
  ASSERT_EQ(r.not_applied.size(), 0U);
  ASSERT_EQ(r.applied.size(), 1U);
  int raised = 0;
  for (const auto& task : std::filesystem::directory_iterator("/proc/self/task")) {
    std::ifstream comm(task.path() / "comm");
    std::string name;
    std::getline(comm, name);
    if (name != "recv" && name != "recvUC" && name != "recvMC") continue;
    const auto tid = static_cast<pid_t>(std::stol(task.path().filename().string()));
    sched_param now{};
    EXPECT_EQ(sched_getscheduler(tid), SCHED_FIFO) << name;
    ASSERT_EQ(sched_getparam(tid, &now), 0);
    EXPECT_EQ(now.sched_priority, 60) << name;
    ++raised;
  }
  EXPECT_GE(raised, 2) << "recv and recvUC (no multicast on loopback)";
}

TEST(DdsLoopback, AFailedCallNamesItsTopicAndTheReason) {
  const Participant participant = make_participant(kDomain);
  const Qos qos;
  try {
    (void)make_topic(participant.get(), ehlc_ActuatorState_desc, "not a valid name!", qos);
    FAIL() << "an invalid topic name was accepted";
  } catch (const DdsError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("dds_create_topic(topic 'not a valid name!', type ehlc::ActuatorState)"), std::string::npos)
        << what;
    EXPECT_LT(e.code(), 0);
  }
  EXPECT_THROW((void)make_participant(static_cast<dds_domainid_t>(DDS_DOMAIN_DEFAULT - 1)), DdsError);
}

}  // namespace
}  // namespace ehlc::io::dds
