// A DDS tool that knows none of our files finds our topics and their types: this test's
// discoverer links no generated type. It reads the DCPSPublication built-in topic, takes each
// endpoint's type information and asks the domain for the complete type object, down to the
// member names. The writers run in a child process (fork before the parent touches DDS), so the
// types can only come over the wire.
#include <dds/dds.h>
// Cyclone's type library (installed with it): ddsi_typewrap.h needs ddsi_xqos.h first.
#include <dds/ddsi/ddsi_xqos.h>

#include <dds/ddsi/ddsi_typelib.h>
#include <dds/ddsi/ddsi_xt_impl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "child_guard.h"
#include "ehlc.h"
#include "ehlc/io/dds/api.h"

namespace ehlc::io::dds::discovery_test {
namespace {

using namespace std::chrono_literals;

constexpr dds_domainid_t kDomain = EHLC_TEST_DDS_DOMAIN + 1;  // its own domain: it spawns a peer

// The child: writers of the state and telemetry topics, alive until its parent kills it.
[[noreturn]] void publish_until_killed() {
  (void)prctl(PR_SET_PDEATHSIG, SIGKILL);
  try {
    const Participant participant = make_participant(kDomain);
    Qos qos;
    qos.reliable();
    const Entity state = make_topic(participant.get(), ehlc_ActuatorState_desc, "ehlc_actuator_state", qos);
    const Entity telemetry = make_topic(participant.get(), ehlc_ControllerTelemetry_desc, "ehlc_telemetry", qos);
    Writer<ehlc_ActuatorState> w1(participant.get(), state, qos, "ehlc_actuator_state");
    Writer<ehlc_ControllerTelemetry> w2(participant.get(), telemetry, qos, "ehlc_telemetry");
    std::this_thread::sleep_for(30s);
  } catch (...) {
    _exit(2);
  }
  _exit(0);
}

// The member names of the complete type object of `info`, fetched from the domain.
std::vector<std::string> member_names(dds_entity_t participant, const dds_typeinfo_t* info) {
  const ddsi_typeid_t* id = ddsi_typeinfo_complete_typeid(info);
  if (id == nullptr) return {};
  dds_typeobj_t* obj = nullptr;
  (void)check(dds_get_typeobj(participant, id, DDS_SECS(5), &obj), "dds_get_typeobj");
  std::vector<std::string> names;
  const DDS_XTypes_TypeObject& x = obj->x;
  if (x._d == DDS_XTypes_EK_COMPLETE && x._u.complete._d == DDS_XTypes_TK_STRUCTURE) {
    const DDS_XTypes_CompleteStructMemberSeq& members = x._u.complete._u.struct_type.member_seq;
    for (std::uint32_t i = 0; i < members._length; ++i) names.emplace_back(members._buffer[i].detail.name);
  }
  (void)dds_free_typeobj(obj);
  return names;
}

TEST(DdsDiscovery, AToolWithoutOurTypesFindsTheTopicsAndTheirMembers) {
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) publish_until_killed();
  const test::ChildGuard guard(child);
  std::map<std::string, std::pair<std::string, std::vector<std::string>>> found;  // topic -> type, members
  {
    const Participant participant = make_participant(kDomain);
    const Entity reader(dds_create_reader(participant.get(), DDS_BUILTIN_TOPIC_DCPSPUBLICATION, nullptr, nullptr),
                        "dds_create_reader(DCPSPublication)");
    const auto until = std::chrono::steady_clock::now() + 20s;
    while (found.size() < 2 && std::chrono::steady_clock::now() < until) {
      void* samples[1] = {nullptr};
      dds_sample_info_t info;
      const dds_return_t n = check(dds_take(reader.get(), samples, &info, 1, 1), "dds_take(DCPSPublication)");
      if (n == 0) {
        std::this_thread::sleep_for(10ms);
        continue;
      }
      auto* ep = static_cast<dds_builtintopic_endpoint_t*>(samples[0]);
      const std::string topic = ep->topic_name != nullptr ? ep->topic_name : "";
      if (info.valid_data && topic.rfind("ehlc_", 0) == 0) {
        const dds_typeinfo_t* type_info = nullptr;
        (void)check(dds_builtintopic_get_endpoint_type_info(ep, &type_info), "dds_builtintopic_get_endpoint_type_info");
        EXPECT_NE(type_info, nullptr) << topic << " carries no type information";
        if (type_info != nullptr) found[topic] = {ep->type_name, member_names(participant.get(), type_info)};
      }
      (void)dds_return_loan(reader.get(), samples, n);
    }
  }

  ASSERT_EQ(found.count("ehlc_actuator_state"), 1U);
  ASSERT_EQ(found.count("ehlc_telemetry"), 1U);
  EXPECT_EQ(found["ehlc_actuator_state"].first, "ehlc::ActuatorState");
  EXPECT_EQ(found["ehlc_telemetry"].first, "ehlc::ControllerTelemetry");
  EXPECT_EQ(found["ehlc_actuator_state"].second,
            (std::vector<std::string>{"actuator_id", "sequence_number", "plant_time_ns", "position_m", "velocity_m_s",
                                      "motor_speed_rad_s", "load_pressure_pa", "accumulator_pa", "temperature_c",
                                      "valid", "drive"}));
  const std::vector<std::string>& telemetry = found["ehlc_telemetry"].second;
  ASSERT_GE(telemetry.size(), 3U);
  EXPECT_EQ(telemetry[0], "actuator_id");
  EXPECT_EQ(telemetry[1], "tick");
  EXPECT_EQ(telemetry.back(), "asked_velocity_m_s");  // appended after skipped_before
}

}  // namespace
}  // namespace ehlc::io::dds::discovery_test
