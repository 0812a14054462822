// The topic table, and what `ehlc topics` reads off a domain: a child process writes every
// topic with the table's QoS (and reads two), the parent lists the domain from the built-in
// topics alone.
#include "ehlc/io/dds/topics.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "child_guard.h"

namespace ehlc::io::dds::topics_test {
namespace {

using namespace std::chrono_literals;

constexpr dds_domainid_t kDomain = EHLC_TEST_DDS_DOMAIN + 2;

[[noreturn]] void write_every_topic_until_killed() {
  (void)prctl(PR_SET_PDEATHSIG, SIGKILL);
  try {
    const Participant participant = make_participant(kDomain);
    std::vector<Entity> keep;
    for (const TopicSpec& t : topics()) {
      Qos qos;
      apply(t.qos, qos);
      keep.push_back(make_topic(participant.get(), *t.type, t.name, qos));
      keep.emplace_back(dds_create_writer(participant.get(), keep.back().get(), qos.get(), nullptr), "writer");
      if (std::string(t.name) == "ehlc_actuator_command" || std::string(t.name) == "ehlc_telemetry") {
        keep.emplace_back(dds_create_reader(participant.get(), keep[keep.size() - 2].get(), qos.get(), nullptr),
                          "reader");
      }
    }
    std::this_thread::sleep_for(30s);
  } catch (...) {
    _exit(2);
  }
  _exit(0);
}

const TopicInfo* find(const DomainSnapshot& s, const std::string& name) {
  for (const TopicInfo& t : s.topics) {
    if (t.name == name) return &t;
  }
  return nullptr;
}

TEST(DdsTopics, TheTableNamesEachTypeOnceAndRefusesAnUnknownTopic) {
  ASSERT_EQ(topics().size(), 9U);
  EXPECT_FALSE(topic("ehlc_axis_request").qos.transient_local) << "an old request is never acted on";
  EXPECT_EQ(topic("ehlc_actuator_state").qos.depth, 16);
  EXPECT_TRUE(topic("ehlc_rule_base").qos.transient_local);
  EXPECT_FALSE(topic("ehlc_actuator_state").qos.transient_local);
  try {
    (void)topic("ehlc_state");
    FAIL() << "an unknown topic was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no topic 'ehlc_state'; the topics are 'ehlc_actuator_state'"),
              std::string::npos)
        << e.what();
  }
}

TEST(DdsTopics, DiscoveryListsEveryTopicWithItsTypeEndpointsAndQos) {
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) write_every_topic_until_killed();
  DomainSnapshot s;
  {
    const test::ChildGuard guard(child);
    for (int attempt = 0; attempt < 10 && s.topics.size() < topics().size(); ++attempt) s = discover(kDomain, 500ms);
  }

  EXPECT_EQ(s.participants, 1U);
  for (const TopicSpec& spec : topics()) {
    const TopicInfo* t = find(s, spec.name);
    ASSERT_NE(t, nullptr) << spec.name << " was not discovered";
    EXPECT_EQ(t->type, spec.type->m_typename) << spec.name;
    EXPECT_EQ(t->writers, 1U) << spec.name;
    EXPECT_EQ(t->reliable, spec.qos.reliable) << spec.name;
    EXPECT_EQ(t->transient_local, spec.qos.transient_local) << spec.name;
    EXPECT_EQ(t->depth, spec.qos.depth) << spec.name;
  }
  EXPECT_EQ(find(s, "ehlc_telemetry")->readers, 1U);
  EXPECT_EQ(find(s, "ehlc_actuator_state")->readers, 0U);
}

}  // namespace
}  // namespace ehlc::io::dds::topics_test
