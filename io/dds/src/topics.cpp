#include "ehlc/io/dds/topics.h"

#include <algorithm>
#include <array>
#include <exception>
#include <map>
#include <stdexcept>
#include <thread>

#include "ehlc.h"

namespace ehlc::io::dds {
namespace {

// The table (docs/dds.md, "Topics and QoS"). A stepped run needs every state and command
// delivered (one lost sample would stall it), so they are reliable; the controller's reports
// are reliable with a depth that rides out a slow reader; what a late-joining tool must see at
// once (the model, the run, the last events) is transient-local. An operator's request is
// reliable and volatile: one written before this controller existed is never acted on. The
// commands keep 1024 (writer and reader): a plant node or link stalled for up to 1024 periods (1 s
// at 1 kHz, past any command watchdog up to that) loses none; with 16, a 15 ms stall of the plant
// node's process lost the commands queued behind it (docs/reliability.md, "Soak").
const std::array<TopicSpec, 9> kTopics = {{
    {"ehlc_actuator_state", &ehlc_ActuatorState_desc, {true, false, 16}},
    {"ehlc_actuator_command", &ehlc_ActuatorCommand_desc, {true, false, 1024}},
    {"ehlc_setpoint", &ehlc_Setpoint_desc, {true, false, 1}},
    {"ehlc_telemetry", &ehlc_ControllerTelemetry_desc, {true, false, 1000}},
    {"ehlc_loop_statistics", &ehlc_LoopStatistics_desc, {true, false, 4}},
    {"ehlc_rule_base", &ehlc_RuleBaseInfo_desc, {true, true, 1}},
    {"ehlc_run", &ehlc_RunDescription_desc, {true, true, 1}},
    {"ehlc_event", &ehlc_Event_desc, {true, true, 32}},
    {"ehlc_axis_request", &ehlc_AxisRequest_desc, {true, false, 8}},
}};

struct Endpoint {
  std::string topic;
  std::string type;
  TopicQos qos;
  std::int32_t depth = 0;
};

// The endpoints published on one built-in topic until `until`, by key (an endpoint is counted
// once however often it is announced).
void gather(dds_entity_t participant, dds_entity_t builtin, const char* what, std::map<std::string, Endpoint>& into,
            std::chrono::steady_clock::time_point until) {
  const Entity reader(dds_create_reader(participant, builtin, nullptr, nullptr),
                      std::string("dds_create_reader(") + what + ")");
  while (std::chrono::steady_clock::now() < until) {
    void* samples[1] = {nullptr};
    dds_sample_info_t info;
    const dds_return_t n = check(dds_take(reader.get(), samples, &info, 1, 1), std::string("dds_take(") + what + ")");
    if (n == 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      continue;
    }
    const auto* ep = static_cast<const dds_builtintopic_endpoint_t*>(samples[0]);
    if (info.valid_data && ep->topic_name != nullptr && ep->topic_name[0] != '\0') {
      Endpoint e{ep->topic_name, ep->type_name != nullptr ? ep->type_name : "", {}, 0};
      dds_reliability_kind_t rel = DDS_RELIABILITY_BEST_EFFORT;
      dds_duration_t blocking = 0;
      e.qos.reliable = dds_qget_reliability(ep->qos, &rel, &blocking) && rel == DDS_RELIABILITY_RELIABLE;
      dds_durability_kind_t dur = DDS_DURABILITY_VOLATILE;
      e.qos.transient_local = dds_qget_durability(ep->qos, &dur) && dur == DDS_DURABILITY_TRANSIENT_LOCAL;
      dds_history_kind_t hist = DDS_HISTORY_KEEP_LAST;
      std::int32_t depth = 1;
      if (dds_qget_history(ep->qos, &hist, &depth)) e.depth = hist == DDS_HISTORY_KEEP_ALL ? -1 : depth;
      std::string key(reinterpret_cast<const char*>(ep->key.v), sizeof ep->key.v);
      into[key] = e;
    }
    (void)dds_return_loan(reader.get(), samples, n);
  }
}

}  // namespace

std::span<const TopicSpec> topics() noexcept { return kTopics; }

const TopicSpec& topic(const std::string& name) {
  for (const TopicSpec& t : kTopics) {
    if (name == t.name) return t;
  }
  std::string known;
  for (const TopicSpec& t : kTopics) known += (known.empty() ? "'" : ", '") + std::string(t.name) + "'";
  throw std::invalid_argument("no topic '" + name + "'; the topics are " + known);
}

void apply(const TopicQos& q, Qos& qos) {
  if (q.reliable) {
    qos.reliable();
  } else {
    qos.best_effort();
  }
  qos.keep_last(q.depth);
  if (q.transient_local) {
    qos.transient_local();
    // A late joiner gets the durability service's history, keep-last 1 unless set: the same
    // depth, so that it sees the last 32 events, not the last one.
    qos.late_joiner_depth(q.depth);
  }
}

DomainSnapshot discover(dds_domainid_t domain, std::chrono::milliseconds listen) {
  const Participant participant = make_participant(domain);
  const auto until = std::chrono::steady_clock::now() + listen;
  std::map<std::string, Endpoint> writers;
  std::map<std::string, Endpoint> readers;
  // Readers in turn would each see only part of the window: gather on threads, and carry a
  // failure back to this one.
  std::exception_ptr failed[2];
  const auto on_thread = [&](dds_entity_t builtin, const char* what, std::map<std::string, Endpoint>& into, int slot) {
    return std::thread([&, builtin, what, slot] {
      try {
        gather(participant.get(), builtin, what, into, until);
      } catch (...) {
        failed[slot] = std::current_exception();
      }
    });
  };
  std::thread w = on_thread(DDS_BUILTIN_TOPIC_DCPSPUBLICATION, "DCPSPublication", writers, 0);
  std::thread r = on_thread(DDS_BUILTIN_TOPIC_DCPSSUBSCRIPTION, "DCPSSubscription", readers, 1);
  DomainSnapshot snapshot;
  {
    const Entity p(dds_create_reader(participant.get(), DDS_BUILTIN_TOPIC_DCPSPARTICIPANT, nullptr, nullptr),
                   "dds_create_reader(DCPSParticipant)");
    std::this_thread::sleep_until(until);
    void* samples[64] = {};
    dds_sample_info_t infos[64];
    const dds_return_t n = check(dds_read(p.get(), samples, infos, 64, 64), "dds_read(DCPSParticipant)");
    for (dds_return_t i = 0; i < n; ++i) snapshot.participants += infos[i].valid_data ? 1U : 0U;
    if (n > 0) (void)dds_return_loan(p.get(), samples, n);
    if (snapshot.participants > 0) --snapshot.participants;  // ourselves
  }
  w.join();
  r.join();
  for (const std::exception_ptr& e : failed) {
    if (e) std::rethrow_exception(e);
  }
  std::map<std::string, TopicInfo> by_name;
  const auto add = [&](const std::map<std::string, Endpoint>& endpoints, bool writer) {
    for (const auto& [key, e] : endpoints) {
      if (e.topic.rfind("DCPS", 0) == 0) continue;  // the built-in topics themselves
      TopicInfo& t = by_name[e.topic];
      if (t.name.empty()) t = {e.topic, e.type, 0, 0, e.qos.reliable, e.qos.transient_local, e.depth};
      ++(writer ? t.writers : t.readers);
    }
  };
  add(writers, true);
  add(readers, false);
  for (auto& [name, t] : by_name) snapshot.topics.push_back(t);
  return snapshot;
}

}  // namespace ehlc::io::dds
