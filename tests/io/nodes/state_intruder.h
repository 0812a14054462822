// A third participant that writes states for an axis beside the real plant (issue 26): it reads
// the plant's own state stream and, for each plant state k, writes one of its own numbered k +
// lead (above the plant's), plausible (a position inside the stroke, every validity bit set) or
// not (NaN). Used in process by tests/io/nodes/trust_test.cpp and, as its own process with a
// granted plant identity, by ehlc_test_state_intruder (tests/io/nodes/security_nodes_test.sh).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>
#include <thread>
#include <utility>
#include <vector>

#include "ehlc/control/signals.h"
#include "ehlc/io/dds/transport.h"

namespace ehlc::test {

class StateIntruder {
 public:
  struct Options {
    std::uint16_t axis = 1;
    double position_m = 0.01;  ///< inside the stroke and the soft limits, far from the plant's
    bool not_finite = false;   ///< NaN position and speed instead
    std::uint64_t lead = 1;    ///< its numbers: the plant's + lead
  };

  StateIntruder(dds_domainid_t domain, const Options& o)
      : o_(o),
        participant_(domain),
        topics_(participant_.get()),
        writer_(io::dds::make_writer<ehlc_ActuatorState>(topics_, topics_.state, "ehlc_actuator_state")),
        reader_(make_reader(topics_)) {
    (void)io::dds::check(dds_get_guid(participant_.get(), &self_), "dds_get_guid(intruder)");
    thread_ = std::thread([this] { loop(); });
  }
  StateIntruder(const StateIntruder&) = delete;
  StateIntruder& operator=(const StateIntruder&) = delete;
  ~StateIntruder() { stop(); }

  void stop() {
    done_.store(true, std::memory_order_release);
    if (thread_.joinable()) thread_.join();
  }
  /// States it wrote.
  [[nodiscard]] std::uint64_t written() const noexcept { return written_.load(std::memory_order_relaxed); }
  /// Readers of other participants its writer matched: what security admitted it to.
  [[nodiscard]] std::uint32_t readers_of_others() const { return count_others(writer_.entity().get()); }

 private:
  // Best-effort: it matches the plant's writer at either timing (a reliable reader would not
  // match a real-time plant's best-effort writer, dds/transport.h's state_qos).
  static io::dds::Reader<ehlc_ActuatorState> make_reader(const io::dds::Topics& t) {
    io::dds::Qos q;
    io::dds::state_qos(io::LinkTiming::kRealtime, q);
    return {t.participant, t.state, q, "ehlc_actuator_state"};
  }

  std::uint32_t count_others(dds_entity_t writer) const {
    dds_instance_handle_t handles[64];
    const dds_return_t n =
        io::dds::check(dds_get_matched_subscriptions(writer, handles, 64), "dds_get_matched_subscriptions");
    std::uint32_t others = 0;
    for (dds_return_t i = 0; i < n && i < 64; ++i) {
      dds_builtintopic_endpoint_t* ep = dds_get_matched_subscription_data(writer, handles[i]);
      if (ep == nullptr) continue;
      if (std::memcmp(&ep->participant_key, &self_, sizeof self_) != 0) ++others;
      dds_builtintopic_free_endpoint(ep);
    }
    return others;
  }

  // The plant's states, not its own: by the writer's participant.
  bool from_plant(dds_instance_handle_t writer) {
    for (const auto& [h, plant] : seen_) {
      if (h == writer) return plant;
    }
    dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reader_.entity().get(), writer);
    if (ep == nullptr) return false;
    const bool plant = std::memcmp(&ep->participant_key, &self_, sizeof self_) != 0;
    dds_builtintopic_free_endpoint(ep);
    seen_.emplace_back(writer, plant);
    return plant;
  }

  void loop() {
    while (!done_.load(std::memory_order_acquire)) {
      bool any = false;
      dds_sample_info_t info;
      while (const std::optional<ehlc_ActuatorState> s = reader_.take(info)) {
        if (s->actuator_id != o_.axis || !from_plant(info.publication_handle)) continue;
        ehlc_ActuatorState fake = *s;
        fake.sequence_number = s->sequence_number + o_.lead;
        fake.position_m = o_.not_finite ? std::numeric_limits<double>::quiet_NaN() : o_.position_m;
        fake.velocity_m_s = o_.not_finite ? std::numeric_limits<double>::quiet_NaN() : 0.0;
        fake.motor_speed_rad_s = 0.0;
        fake.valid = control::kSignalPosition | control::kSignalVelocity | control::kSignalMotorSpeed |
                     control::kSignalLoadPressure | control::kSignalAccumulator | control::kSignalTemperature;
        fake.drive = 0;
        writer_.write(fake);
        written_.fetch_add(1, std::memory_order_relaxed);
        any = true;
      }
      if (!any) std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
  }

  Options o_;
  io::dds::Participant participant_;
  io::dds::Topics topics_;
  io::dds::Writer<ehlc_ActuatorState> writer_;
  io::dds::Reader<ehlc_ActuatorState> reader_;
  dds_guid_t self_{};
  std::vector<std::pair<dds_instance_handle_t, bool>> seen_;
  std::atomic<bool> done_{false};
  std::atomic<std::uint64_t> written_{0};
  std::thread thread_;
};

}  // namespace ehlc::test
