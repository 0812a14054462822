// The DDS topics of ehlc, in one table: each topic's name, generated type and QoS
// (docs/dds.md gives the reasons), and what is on a domain, read from the built-in topics the
// way any DDS tool sees it.
#pragma once

#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "ehlc/io/dds/api.h"

namespace ehlc::io::dds {

/// How a topic's samples are kept and delivered.
struct TopicQos {
  bool reliable = true;
  bool transient_local = false;  ///< a late-joining reader gets the last samples of each instance
  std::int32_t depth = 1;        ///< keep-last depth per instance
};

struct TopicSpec {
  const char* name = nullptr;                    ///< "ehlc_actuator_state"
  const dds_topic_descriptor_t* type = nullptr;  ///< the generated type (idl/ehlc.idl)
  TopicQos qos;
};

/// Every topic of ehlc, in the order of idl/ehlc.idl.
std::span<const TopicSpec> topics() noexcept;

/// The topic called `name`; throws std::invalid_argument naming the known topics otherwise.
const TopicSpec& topic(const std::string& name);

/// The QoS of a topic's readers and writers.
void apply(const TopicQos& q, Qos& qos);

/// One topic as seen on the domain.
struct TopicInfo {
  std::string name;
  std::string type;
  std::uint32_t writers = 0;
  std::uint32_t readers = 0;
  bool reliable = false;  ///< as its first endpoint declared it
  bool transient_local = false;
  std::int32_t depth = 0;  ///< keep-last depth; -1 for keep-all
};

/// What is on `domain`: the participants and every topic with writers or readers, from the
/// DCPSParticipant, DCPSPublication and DCPSSubscription built-in topics, gathered for
/// `listen` (discovery takes a moment). Our own participant is left out.
struct DomainSnapshot {
  std::uint32_t participants = 0;
  std::vector<TopicInfo> topics;  ///< sorted by name
};
DomainSnapshot discover(dds_domainid_t domain, std::chrono::milliseconds listen);

}  // namespace ehlc::io::dds
