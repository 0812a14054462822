// A thin C++ face over Cyclone DDS's C API (dds/dds.h) and the generated topic types
// (idl/ehlc.idl): entities that delete themselves, QoS built by name, typed writers and
// readers. Every dds_return_t is checked; a failure throws DdsError naming the call, the
// entity and the topic ("dds_create_topic(topic 'ehlc_actuator_state'): Bad Parameter").
//
// None of this is for the fast thread: Cyclone's calls lock and allocate (docs/dds.md).
#pragma once

#include <dds/dds.h>

#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

namespace ehlc::io::dds {

/// A Cyclone DDS call that failed; what() names the call, the entity or topic, and the reason.
class DdsError : public std::runtime_error {
 public:
  DdsError(const std::string& what, dds_return_t code);
  [[nodiscard]] dds_return_t code() const noexcept { return code_; }

 private:
  dds_return_t code_;
};

/// rc if it is not negative; otherwise throws DdsError("<what>: <Cyclone's text>").
dds_return_t check(dds_return_t rc, const std::string& what);

/// Owns one DDS entity (participant, topic, reader, writer, waitset...) and deletes it, with
/// its children, when it goes.
class Entity {
 public:
  Entity() = default;
  /// Takes `handle` from a dds_create_* call, checked: a negative handle throws DdsError(what).
  Entity(dds_entity_t handle, const std::string& what);
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  Entity(Entity&& other) noexcept : handle_(std::exchange(other.handle_, 0)) {}
  Entity& operator=(Entity&& other) noexcept;
  ~Entity();

  [[nodiscard]] dds_entity_t get() const noexcept { return handle_; }

 private:
  dds_entity_t handle_ = 0;
};

/// A QoS policy set, built by name.
class Qos {
 public:
  Qos();
  Qos(const Qos&) = delete;
  Qos& operator=(const Qos&) = delete;
  ~Qos();

  Qos& reliable(std::chrono::milliseconds max_blocking = std::chrono::milliseconds(100));
  Qos& best_effort();
  Qos& keep_last(std::int32_t depth);
  Qos& keep_all();
  Qos& transient_local();
  /// Samples per instance a transient-local writer keeps for late-joining readers. Cyclone
  /// takes this from the durability-service history, keep-last 1 unless set, not from the
  /// history depth.
  Qos& late_joiner_depth(std::int32_t depth) {
    dds_qset_durability_service(qos_, 0, DDS_HISTORY_KEEP_LAST, depth, DDS_LENGTH_UNLIMITED, DDS_LENGTH_UNLIMITED,
                                DDS_LENGTH_UNLIMITED);
    return *this;
  }
  [[nodiscard]] const dds_qos_t* get() const noexcept { return qos_; }

 private:
  dds_qos_t* qos_;
};

/// A participant on `domain`, and the domain itself when this participant created it.
/// CYCLONEDDS_URI configures the domain; where it is unset or empty, the shipped loopback
/// configuration does (io/dds/loopback.xml, compiled in), so that nothing leaves the machine
/// unless the user configures it (docs/dds.md). EHLC_DDS_SECURITY=DIR adds DDS Security with
/// the identity in DIR to either (dds/security.h, docs/security.md); a file missing from DIR
/// throws std::invalid_argument naming it.
class Participant {
 public:
  explicit Participant(dds_domainid_t domain);
  [[nodiscard]] dds_entity_t get() const noexcept { return participant_.get(); }
  /// Whether this participant's domain runs on the compiled-in loopback configuration.
  [[nodiscard]] bool on_loopback_default() const noexcept { return domain_.get() > 0 && loopback_; }

 private:
  bool loopback_ = false;  // set by the domain's creation, before it
  Entity domain_;          // declared before the participant: deleted after it
  Entity participant_;
};

/// The shipped loopback configuration (io/dds/loopback.xml), as compiled in.
const char* loopback_configuration() noexcept;

Participant make_participant(dds_domainid_t domain);

/// The topic `name` of the generated type `type`.
Entity make_topic(dds_entity_t participant, const dds_topic_descriptor_t& type, const std::string& name,
                  const Qos& qos);

/// Publication- or subscription-matched count of a writer or reader.
std::uint32_t matched(const Entity& endpoint, bool writer, const std::string& what);

/// A writer of samples of the generated C type T on one topic.
template <typename T>
class Writer {
 public:
  Writer(dds_entity_t participant, const Entity& topic, const Qos& qos, std::string topic_name)
      : name_(std::move(topic_name)),
        writer_(dds_create_writer(participant, topic.get(), qos.get(), nullptr),
                "dds_create_writer(topic '" + name_ + "')") {}

  /// The error text is built only on failure: the I/O thread writes every period.
  void write(const T& sample) {
    const dds_return_t rc = dds_write(writer_.get(), &sample);
    if (rc < 0) throw DdsError("dds_write(topic '" + name_ + "')", rc);
  }
  /// Readers matched so far.
  [[nodiscard]] std::uint32_t readers() const { return matched(writer_, true, "writer of topic '" + name_ + "'"); }
  [[nodiscard]] const Entity& entity() const noexcept { return writer_; }

 private:
  std::string name_;
  Entity writer_;
};

/// Samples taken on loan from a reader, given back to it when this goes (dds_return_loan):
/// Cyclone owns them and whatever they point to (strings, sequences) until then.
class ReaderLoan {
 public:
  ReaderLoan(dds_entity_t reader, void** samples, std::int32_t n) noexcept
      : reader_(reader), samples_(samples), n_(n) {}
  ReaderLoan(const ReaderLoan&) = delete;
  ReaderLoan& operator=(const ReaderLoan&) = delete;
  ~ReaderLoan() {
    // Fails only for a reader that is gone already, and its loans with it.
    if (n_ > 0) (void)dds_return_loan(reader_, samples_, n_);
  }

 private:
  dds_entity_t reader_;
  void** samples_;
  std::int32_t n_;
};

/// A reader of samples of the generated C type T. take() copies a sample out by value: for
/// types without strings or sequences only. take_each() lends them, for any type.
template <typename T>
class Reader {
 public:
  Reader(dds_entity_t participant, const Entity& topic, const Qos& qos, std::string topic_name)
      : name_(std::move(topic_name)),
        reader_(dds_create_reader(participant, topic.get(), qos.get(), nullptr),
                "dds_create_reader(topic '" + name_ + "')") {}

  /// The next valid sample, if one is there (never blocks).
  std::optional<T> take() {
    dds_sample_info_t info;
    return take(info);
  }
  /// The same, with its sample info (its writer: info.publication_handle).
  std::optional<T> take(dds_sample_info_t& info) {
    for (;;) {
      T sample{};
      void* samples[1] = {&sample};
      const dds_return_t n = dds_take(reader_.get(), samples, &info, 1, 1);
      if (n < 0) throw DdsError("dds_take(topic '" + name_ + "')", n);
      if (n == 0) return std::nullopt;
      if (info.valid_data) return sample;  // else a disposal or unregistration: skip it
    }
  }
  /// Takes the samples that are there (never blocks), up to kBatch, on loan, and calls
  /// visit(const T&) on each valid one; the loan goes back when visit is done with the last,
  /// or throws. What visit keeps of a string it copies. Returns the samples taken, valid or
  /// not (disposals, unregistrations): 0 when there were none.
  template <typename Visit>
  std::int32_t take_each(Visit&& visit) {
    std::array<void*, kBatch> samples{};  // null: Cyclone lends the buffers
    std::array<dds_sample_info_t, kBatch> infos{};
    const dds_return_t n =
        check(dds_take(reader_.get(), samples.data(), infos.data(), kBatch, kBatch), "dds_take(topic '" + name_ + "')");
    const ReaderLoan loan(reader_.get(), samples.data(), n);
    for (dds_return_t i = 0; i < n; ++i) {
      if (infos[static_cast<std::size_t>(i)].valid_data)
        visit(*static_cast<const T*>(samples[static_cast<std::size_t>(i)]));
    }
    return n;
  }
  static constexpr std::int32_t kBatch = 16;
  /// Writers matched so far.
  [[nodiscard]] std::uint32_t writers() const { return matched(reader_, false, "reader of topic '" + name_ + "'"); }
  [[nodiscard]] const Entity& entity() const noexcept { return reader_; }

 private:
  std::string name_;
  Entity reader_;
};

}  // namespace ehlc::io::dds
