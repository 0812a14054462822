#include "ehlc/io/dds/api.h"

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

#include "ehlc/io/dds/security.h"
#include "embedded_dds.h"

namespace ehlc::io::dds {

DdsError::DdsError(const std::string& what, dds_return_t code)
    : std::runtime_error(what + ": " + dds_strretcode(code)), code_(code) {}

dds_return_t check(dds_return_t rc, const std::string& what) {
  if (rc < 0) throw DdsError(what, rc);
  return rc;
}

Entity::Entity(dds_entity_t handle, const std::string& what) : handle_(check(handle, what)) {}

Entity& Entity::operator=(Entity&& other) noexcept {
  if (this != &other) {
    if (handle_ > 0) (void)dds_delete(handle_);
    handle_ = std::exchange(other.handle_, 0);
  }
  return *this;
}

Entity::~Entity() {
  // A failed delete leaves nothing to recover here; the domain goes with the process.
  if (handle_ > 0) (void)dds_delete(handle_);
}

Qos::Qos() : qos_(dds_create_qos()) {
  if (qos_ == nullptr) throw DdsError("dds_create_qos", DDS_RETCODE_OUT_OF_RESOURCES);
}

Qos::~Qos() { dds_delete_qos(qos_); }

Qos& Qos::reliable(std::chrono::milliseconds max_blocking) {
  dds_qset_reliability(qos_, DDS_RELIABILITY_RELIABLE, DDS_MSECS(max_blocking.count()));
  return *this;
}

Qos& Qos::best_effort() {
  dds_qset_reliability(qos_, DDS_RELIABILITY_BEST_EFFORT, 0);
  return *this;
}

Qos& Qos::keep_last(std::int32_t depth) {
  dds_qset_history(qos_, DDS_HISTORY_KEEP_LAST, depth);
  return *this;
}

Qos& Qos::keep_all() {
  dds_qset_history(qos_, DDS_HISTORY_KEEP_ALL, DDS_LENGTH_UNLIMITED);
  return *this;
}

Qos& Qos::transient_local() {
  dds_qset_durability(qos_, DDS_DURABILITY_TRANSIENT_LOCAL);
  return *this;
}

const char* loopback_configuration() noexcept { return kLoopbackConfiguration; }

namespace {

// The domain as this process configures it, when it has not created it yet; an empty Entity
// where Cyclone reads CYCLONEDDS_URI itself or the domain exists already. Without
// EHLC_DDS_SECURITY: the loopback configuration where the user has not configured one. With it
// (docs/security.md): the user's configuration, or the loopback one, and the identity's
// <Security> section after it.
Entity default_domain(dds_domainid_t domain, bool& loopback) {
  // NOLINTNEXTLINE(concurrency-mt-unsafe): getenv races only with setenv, which ehlc never calls
  const char* uri = std::getenv("CYCLONEDDS_URI");
  const bool configured = uri != nullptr && uri[0] != '\0';
  const std::optional<std::filesystem::path> identity = security_from_environment();
  if (configured && !identity) return {};
  std::string config = configured ? std::string(uri) : std::string(kLoopbackConfiguration);
  std::string what = configured ? "CYCLONEDDS_URI" : "the loopback configuration";
  if (identity) {
    config += "," + security_configuration(*identity);
    what += " secured as " + identity->string();
  }
  const dds_entity_t d = dds_create_domain(domain, config.c_str());
  if (d == DDS_RETCODE_PRECONDITION_NOT_MET) return {};  // the domain exists in this process already
  loopback = !configured;
  return {d, "dds_create_domain(domain " + std::to_string(domain) + ", " + what + ")"};
}

}  // namespace

Participant::Participant(dds_domainid_t domain)
    : domain_(default_domain(domain, loopback_)),
      participant_(dds_create_participant(domain, nullptr, nullptr),
                   "dds_create_participant(domain " + std::to_string(domain) + ")") {}

Participant make_participant(dds_domainid_t domain) { return Participant(domain); }

Entity make_topic(dds_entity_t participant, const dds_topic_descriptor_t& type, const std::string& name,
                  const Qos& qos) {
  return {dds_create_topic(participant, &type, name.c_str(), qos.get(), nullptr),
          "dds_create_topic(topic '" + name + "', type " + type.m_typename + ")"};
}

std::uint32_t matched(const Entity& endpoint, bool writer, const std::string& what) {
  if (writer) {
    dds_publication_matched_status_t s{};
    (void)check(dds_get_publication_matched_status(endpoint.get(), &s),
                "dds_get_publication_matched_status(" + what + ")");
    return s.current_count;
  }
  dds_subscription_matched_status_t s{};
  (void)check(dds_get_subscription_matched_status(endpoint.get(), &s),
              "dds_get_subscription_matched_status(" + what + ")");
  return s.current_count;
}

}  // namespace ehlc::io::dds
