// DDS Security (docs/security.md) with Cyclone's own plugins, on loopback: a test PKI made at
// test time by security/make_test_pki.sh (a ctest fixture, or this process), and participants
// with the identities it makes. Each identity's participant runs on a domain of its own in this process,
// all of them mapped onto one domain on the wire (ExternalDomainId, EHLC_TEST_DDS_DOMAIN_SECURITY)
// so that they meet as separate processes would. Skipped, and saying so, only when this build
// found no security plugins.
#include <dds/dds.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "ehlc.h"
#include "ehlc/io/dds/api.h"
#include "ehlc/io/dds/security.h"
#include "ehlc/io/dds/topics.h"

namespace ehlc::io::dds::security_test {
namespace {

using namespace std::chrono_literals;

// The domain on the wire, and this process's domains mapped onto it, one per identity.
constexpr dds_domainid_t kWire = EHLC_TEST_DDS_DOMAIN_SECURITY;
constexpr dds_domainid_t kPlantDomain = kWire;
constexpr dds_domainid_t kControllerDomain = kWire + 1;
constexpr dds_domainid_t kMonitorDomain = kWire + 2;
constexpr dds_domainid_t kUnsecuredDomain = kWire + 3;

// The test PKI of this process's tests (SecurityNodes::SetUpTestSuite).
std::filesystem::path& pki() {
  static std::filesystem::path dir;
  return dir;
}

// A new empty directory under /tmp, for this process alone.
std::filesystem::path temporary_directory() {
  char dir[] = "/tmp/ehlc-security-test-XXXXXX";
  if (mkdtemp(dir) == nullptr) throw std::runtime_error("mkdtemp failed");
  return dir;
}

// The domain `local` of this process, on the wire domain, as `identity` (or unsecured: "").
Entity domain_as(dds_domainid_t local, const std::string& identity) {
  std::string config = std::string(loopback_configuration()) + ",<Domain Id=\"any\"><Discovery><ExternalDomainId>" +
                       std::to_string(kWire) + "</ExternalDomainId></Discovery></Domain>";
  if (!identity.empty()) config += "," + security_configuration(pki() / identity);
  return {dds_create_domain(local, config.c_str()),
          "dds_create_domain(" + std::to_string(local) + ", " + (identity.empty() ? "unsecured" : identity) + ")"};
}

// A topic's QoS from the topic table.
struct TableQos {
  explicit TableQos(const std::string& name) { apply(dds::topic(name).qos, qos); }
  Qos qos;
};

// A participant on one of this process's domains, as one identity.
struct Node {
  Node(dds_domainid_t local, const std::string& identity)
      : domain(domain_as(local, identity)),
        participant(dds_create_participant(local, nullptr, nullptr),
                    "dds_create_participant(" + (identity.empty() ? std::string("unsecured") : identity) + ")") {}

  [[nodiscard]] Entity topic(const std::string& name) const {
    return make_topic(participant.get(), *dds::topic(name).type, name, TableQos(name).qos);
  }

  Entity domain;  // declared first: deleted after the participant
  Entity participant;
};

// The test PKI: the one ctest's fixture made (EHLC_TEST_SECURITY_PKI, tests/CMakeLists.txt), or
// one made by the script into a temporary directory for this process's tests and removed after
// them.
class SecurityNodes : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!security_plugins_found()) return;
    // NOLINTNEXTLINE(concurrency-mt-unsafe): no thread of this process calls setenv meanwhile
    const char* given = std::getenv("EHLC_TEST_SECURITY_PKI");
    if (given != nullptr && given[0] != '\0') {
      pki() = given;
      return;
    }
    pki() = temporary_directory();
    made_here() = true;
    const std::string command = std::string("bash ") + EHLC_SOURCE_DIR + "/security/make_test_pki.sh " +
                                pki().string() + " 1 > " + (pki() / "make_test_pki.log").string() + " 2>&1";
    // NOLINTNEXTLINE(concurrency-mt-unsafe,cert-env33-c): the script, run before any DDS thread exists
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
  }
  static void TearDownTestSuite() {
    if (made_here()) std::filesystem::remove_all(pki());
  }
  static bool& made_here() {
    static bool made = false;
    return made;
  }
  void SetUp() override {
    if (!security_plugins_found()) {
      GTEST_SKIP() << "this build of ehlc found no DDS Security plugins (libdds_security_auth, _ac, _crypto) when "
                      "it was configured: DDS Security is not tested";
    }
  }
};

template <typename Pred>
bool eventually(Pred&& pred, std::chrono::milliseconds timeout = 10'000ms) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < until) {
    if (pred()) return true;
    std::this_thread::sleep_for(10ms);
  }
  return pred();
}

ehlc_ActuatorCommand command(double speed_rad_s) {
  ehlc_ActuatorCommand c{};
  c.actuator_id = 1;
  c.motor_speed_rad_s = speed_rad_s;
  c.mode = ehlc_COMMAND_RUN;
  return c;
}

// The acceptance's first half: a participant without credentials sees no command endpoint
// within 5 s, and the commands it writes never reach the plant's reader, while the controller's
// do (so discovery works, and it is security that keeps the intruder out).
TEST_F(SecurityNodes, AParticipantWithoutCredentialsSeesNoCommandEndpointAndCommandsNothing) {
  const Node plant(kPlantDomain, "plant");
  const Node controller(kControllerDomain, "controller");
  const Node intruder(kUnsecuredDomain, "");
  const std::string name = "ehlc_actuator_command";
  const Entity plant_topic = plant.topic(name);
  const Entity controller_topic = controller.topic(name);
  const Entity intruder_topic = intruder.topic(name);
  Reader<ehlc_ActuatorCommand> commands(plant.participant.get(), plant_topic, TableQos(name).qos, name);
  Writer<ehlc_ActuatorCommand> controller_writer(controller.participant.get(), controller_topic, TableQos(name).qos,
                                                 name);
  Writer<ehlc_ActuatorCommand> intruder_writer(intruder.participant.get(), intruder_topic, TableQos(name).qos, name);
  // What the intruder can learn of the domain: the built-in topics, as any DDS tool reads them.
  const Entity publications(
      dds_create_reader(intruder.participant.get(), DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr),
      "dds_create_reader(DCPSPublication)");
  const Entity subscriptions(
      dds_create_reader(intruder.participant.get(), DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, nullptr, nullptr),
      "dds_create_reader(DCPSSubscription)");
  dds_guid_t own{};
  ASSERT_EQ(dds_get_guid(intruder.participant.get(), &own), DDS_RETCODE_OK);
  // Command endpoints of other participants the intruder has seen.
  int seen = 0;
  const auto look = [&](const Entity& builtin) {
    void* samples[16] = {};
    dds_sample_info_t infos[16];
    const dds_return_t n = check(dds_take(builtin.get(), samples, infos, 16, 16), "dds_take(built-in topic)");
    for (dds_return_t i = 0; i < n; ++i) {
      const auto* ep = static_cast<const dds_builtintopic_endpoint_t*>(samples[i]);
      if (!infos[i].valid_data || ep->topic_name == nullptr || name != ep->topic_name) continue;
      if (std::memcmp(&ep->participant_key, &own, sizeof own) != 0) ++seen;
    }
    if (n > 0) (void)dds_return_loan(builtin.get(), samples, n);
  };

  ASSERT_TRUE(eventually([&] { return controller_writer.readers() > 0; }))
      << "the controller's command writer never matched the plant's reader: authentication or permissions failed";
  controller_writer.write(command(1.0));

  std::vector<double> received;
  const auto until = std::chrono::steady_clock::now() + 5s;
  while (std::chrono::steady_clock::now() < until) {
    intruder_writer.write(command(666.0));
    look(publications);
    look(subscriptions);
    while (auto c = commands.take()) received.push_back(c->motor_speed_rad_s);
    std::this_thread::sleep_for(50ms);
  }
  while (auto c = commands.take()) received.push_back(c->motor_speed_rad_s);
  EXPECT_EQ(seen, 0) << "the intruder saw a command endpoint of a secured participant";
  EXPECT_EQ(intruder_writer.readers(), 0U) << "the intruder's command writer matched a reader";
  EXPECT_EQ(commands.writers(), 1U) << "the plant's command reader matched a writer besides the controller's";
  ASSERT_EQ(received.size(), 1U) << "the plant received commands besides the controller's one";
  EXPECT_EQ(received.front(), 1.0);
}

// The rest of the topics an intruder would write: fake state to the controller, setpoints and
// enable or reset requests to the controller (an operator's). Its writers match no secured
// reader and nothing it writes arrives in 2 s of writing, while the plant's state does (so
// discovery works, and it is security that keeps the intruder out).
template <typename T>
struct IntruderTry {
  IntruderTry(const Node& reader_node, const Node& intruder, const std::string& name)
      : reader_topic(reader_node.topic(name)),
        intruder_topic(intruder.topic(name)),
        reader(reader_node.participant.get(), reader_topic, TableQos(name).qos, name),
        writer(intruder.participant.get(), intruder_topic, TableQos(name).qos, name) {}
  Entity reader_topic;
  Entity intruder_topic;
  Reader<T> reader;
  Writer<T> writer;
  std::size_t received = 0;
  void write_and_take(const T& sample) {
    writer.write(sample);
    while (reader.take()) ++received;
  }
};

TEST_F(SecurityNodes, AParticipantWithoutCredentialsReachesNoStateSetpointOrRequestReader) {
  const Node plant(kPlantDomain, "plant");
  const Node controller(kControllerDomain, "controller");
  const Node intruder(kUnsecuredDomain, "");
  IntruderTry<ehlc_ActuatorState> state(controller, intruder, "ehlc_actuator_state");
  IntruderTry<ehlc_Setpoint> setpoint(controller, intruder, "ehlc_setpoint");
  IntruderTry<ehlc_AxisRequest> request(controller, intruder, "ehlc_axis_request");
  const std::string name = "ehlc_actuator_state";
  const Entity plant_topic = plant.topic(name);
  Writer<ehlc_ActuatorState> plant_states(plant.participant.get(), plant_topic, TableQos(name).qos, name);
  ASSERT_TRUE(eventually([&] { return plant_states.readers() > 0; }))
      << "the plant's state writer never matched the controller's reader: authentication or permissions failed";
  ehlc_ActuatorState fake{};
  fake.actuator_id = 1;
  fake.position_m = 0.2;
  ehlc_Setpoint sp{};
  sp.actuator_id = 1;
  sp.position_m = 0.2;
  ehlc_AxisRequest enable{};
  enable.actuator_id = 1;
  enable.request = ehlc_REQUEST_ENABLE;
  std::string origin = "intruder";
  enable.origin = origin.data();
  const auto until = std::chrono::steady_clock::now() + 2s;
  while (std::chrono::steady_clock::now() < until) {
    state.write_and_take(fake);
    setpoint.write_and_take(sp);
    request.write_and_take(enable);
    std::this_thread::sleep_for(50ms);
  }
  EXPECT_EQ(state.writer.readers(), 0U) << "the intruder's state writer matched a reader";
  EXPECT_EQ(setpoint.writer.readers(), 0U) << "the intruder's setpoint writer matched a reader";
  EXPECT_EQ(request.writer.readers(), 0U) << "the intruder's axis-request writer matched a reader";
  EXPECT_EQ(state.received, 0U) << "a fake state reached the controller";
  EXPECT_EQ(setpoint.received, 0U) << "a setpoint of the intruder reached the controller";
  EXPECT_EQ(request.received, 0U) << "an enable request of the intruder reached the controller";
  EXPECT_EQ(state.reader.writers(), 1U) << "the controller's state reader matched a writer besides the plant's";
}

// The read-only identity subscribes to telemetry and receives what the controller writes.
TEST_F(SecurityNodes, TheMonitorReceivesTheControllersTelemetry) {
  const Node controller(kControllerDomain, "controller");
  const Node monitor(kMonitorDomain, "monitor");
  const std::string name = "ehlc_telemetry";
  const Entity controller_topic = controller.topic(name);
  const Entity monitor_topic = monitor.topic(name);
  Writer<ehlc_ControllerTelemetry> writer(controller.participant.get(), controller_topic, TableQos(name).qos, name);
  Reader<ehlc_ControllerTelemetry> reader(monitor.participant.get(), monitor_topic, TableQos(name).qos, name);
  ASSERT_TRUE(eventually([&] { return writer.readers() > 0; }))
      << "the controller's telemetry writer never matched the monitor's reader";
  ehlc_ControllerTelemetry t{};
  t.actuator_id = 1;
  t.tick = 4242;
  writer.write(t);
  std::vector<std::uint64_t> ticks;
  ASSERT_TRUE(eventually([&] {
    (void)reader.take_each([&](const ehlc_ControllerTelemetry& s) { ticks.push_back(s.tick); });
    return !ticks.empty();
  })) << "no telemetry reached the monitor";
  EXPECT_EQ(ticks, std::vector<std::uint64_t>{4242});
}

// The read-only identity's writers are refused by its own access control, on every topic, and
// the commanding ones first; its readers are not.
TEST_F(SecurityNodes, TheMonitorCannotCreateAWriterOnTheCommandSetpointOrEnableTopics) {
  const Node monitor(kMonitorDomain, "monitor");
  for (const TopicSpec& t : topics()) {
    SCOPED_TRACE(t.name);
    const Entity topic = monitor.topic(t.name);
    const TableQos q(t.name);
    const dds_entity_t writer = dds_create_writer(monitor.participant.get(), topic.get(), q.qos.get(), nullptr);
    EXPECT_EQ(writer, DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) << dds_strretcode(writer);
    const Entity reader(dds_create_reader(monitor.participant.get(), topic.get(), q.qos.get(), nullptr),
                        std::string("dds_create_reader(") + t.name + ")");
  }
}

// Every identity's grant, topic by topic (security/permissions.xml): exactly its writers are
// allowed, and every reader.
TEST_F(SecurityNodes, EachIdentityWritesExactlyTheTopicsItsGrantNames) {
  struct Grant {
    const char* identity;
    std::set<std::string> writes;
  };
  const Grant grants[] = {
      {"controller",
       {"ehlc_actuator_command", "ehlc_telemetry", "ehlc_loop_statistics", "ehlc_rule_base", "ehlc_run", "ehlc_event"}},
      {"plant", {"ehlc_actuator_state", "ehlc_run", "ehlc_event"}},
      {"operator", {"ehlc_setpoint", "ehlc_axis_request"}},
      {"monitor", {}},
  };
  for (const Grant& g : grants) {
    const Node node(kPlantDomain, g.identity);  // one at a time, each domain gone before the next
    for (const TopicSpec& t : topics()) {
      SCOPED_TRACE(std::string(g.identity) + " on " + t.name);
      const Entity topic = node.topic(t.name);
      const TableQos q(t.name);
      const dds_entity_t writer = dds_create_writer(node.participant.get(), topic.get(), q.qos.get(), nullptr);
      if (g.writes.count(t.name) > 0) {
        EXPECT_GT(writer, 0) << dds_strretcode(writer);
      } else {
        EXPECT_EQ(writer, DDS_RETCODE_NOT_ALLOWED_BY_SECURITY) << dds_strretcode(writer);
      }
      const dds_entity_t reader = dds_create_reader(node.participant.get(), topic.get(), q.qos.get(), nullptr);
      EXPECT_GT(reader, 0) << dds_strretcode(reader);
    }
  }
}

// EHLC_DDS_SECURITY=DIR secures every participant ehlc makes (here on CYCLONEDDS_URI's
// configuration, the loopback file); a directory that lacks one of its files is refused with the
// file named.
TEST_F(SecurityNodes, EhlcDdsSecurityMakesParticipantsAuthenticateAsItsIdentity) {
  ASSERT_EQ(setenv("EHLC_DDS_SECURITY", (pki() / "monitor").c_str(), 1), 0);
  {
    const Participant p = make_participant(kWire + 4);
    EXPECT_FALSE(p.on_loopback_default());
    Qos q;
    apply(topic("ehlc_actuator_command").qos, q);
    const Entity t = make_topic(p.get(), ehlc_ActuatorCommand_desc, "ehlc_actuator_command", q);
    EXPECT_EQ(dds_create_writer(p.get(), t.get(), q.get(), nullptr), DDS_RETCODE_NOT_ALLOWED_BY_SECURITY);
  }
  ASSERT_EQ(unsetenv("EHLC_DDS_SECURITY"), 0);

  // Each file of an identity's directory missing in turn, the others there: named.
  const std::filesystem::path scratch = temporary_directory();
  for (const char* missing : kIdentityFiles) {
    SCOPED_TRACE(missing);
    const std::filesystem::path partial = scratch / (std::string("without-") + missing);
    std::filesystem::create_directories(partial);
    for (const char* name : kIdentityFiles) {
      if (std::string(name) != missing) std::filesystem::copy_file(pki() / "monitor" / name, partial / name);
    }
    try {
      (void)security_configuration(partial);
      ADD_FAILURE() << "an identity directory without " << missing << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("no file ") + (partial / missing).string()), std::string::npos)
          << e.what();
    }
  }
  std::filesystem::remove_all(scratch);
}

}  // namespace
}  // namespace ehlc::io::dds::security_test
