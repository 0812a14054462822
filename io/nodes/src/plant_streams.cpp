// The plant node's streams (plant_node_impl.h): its endpoints, its states out, and in
// the commands of the run's controller only, in sequence, each checked by the drive.
#include "plant_node_impl.h"

#include <algorithm>
#include <array>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "ehlc/io/nodes/controller_node.h"
#include "ehlc/io/rig/simulated_plant.h"
#include "ehlc/rt/clock.h"

namespace ehlc::io::plant_node {

Endpoints::Endpoints(const PlantNodeOptions& o)
    : participant(dds::make_node_participant(o.domain)),
      topics(participant.get()),
      states(state_writer(topics, o.timing)),
      commands(reader<ehlc_ActuatorCommand>(topics, topics.command, "ehlc_actuator_command")),
      runs_out(dds::make_writer<ehlc_RunDescription>(topics, topics.run, "ehlc_run")),
      runs_in(dds_create_reader(topics.participant, topics.run.get(), qos("ehlc_run").get(), nullptr),
              "dds_create_reader(topic 'ehlc_run')"),
      events_in(reader<ehlc_Event>(topics, topics.event, "ehlc_event")),
      events(topics, o.axis, ehlc_ROLE_PLANT),
      waitset(dds_create_waitset(topics.participant), "dds_create_waitset(plant node)"),
      command_ready(dds_create_readcondition(commands.get(), DDS_ANY_STATE),
                    "dds_create_readcondition(topic 'ehlc_actuator_command')") {
  (void)dds::check(dds_waitset_attach(waitset.get(), command_ready.get(), 0),
                   "dds_waitset_attach(topic 'ehlc_actuator_command')");
}

dds::Writer<ehlc_ActuatorState> Endpoints::state_writer(const dds::Topics& t, LinkTiming timing) {
  dds::Qos q;
  dds::state_qos(timing, q);
  return {t.participant, t.state, q, "ehlc_actuator_state"};
}

std::unique_ptr<dds::Qos> Endpoints::qos_ptr(const char* name) {
  auto q = std::make_unique<dds::Qos>();
  dds::topic_qos(name, *q);
  return q;
}

const dds::Qos& Endpoints::qos(const char* name) {
  static std::map<std::string, std::unique_ptr<dds::Qos>> cache;
  auto& q = cache[name];
  if (!q) q = qos_ptr(name);
  return *q;
}

void Node::publish(plant::Actuator& a, std::uint64_t sequence, std::uint32_t drive) {
  SimulatedPlant sim(a, 0.0);
  control::SensorFrame f;
  (void)sim.read_from_rt(sequence, f);
  f.sequence = sequence;
  f.drive = drive;
  last_state_ = dds::to_state(o_.axis, f);
  // Before the write, as ddsperf stamps its ping: on loopback the write sends the datagram and
  // may wake the controller before it returns.
  round_trips_->written(sequence, now());
  ep_.states.write(last_state_);
}

void Node::publish_again() {
  ++published_again_;
  ep_.states.write(last_state_);
}

std::optional<Node::Taken> Node::take_commands() {
  std::optional<Taken> newest;
  std::uint64_t taken = 0;
  for (;;) {
    ehlc_ActuatorCommand c{};
    void* samples[1] = {&c};
    dds_sample_info_t info;
    const dds_return_t n =
        dds::check(dds_take(ep_.commands.get(), samples, &info, 1, 1), "dds_take(topic 'ehlc_actuator_command')");
    if (n == 0) break;
    if (!info.valid_data || c.actuator_id != o_.axis) continue;
    if (!from_bound_controller(info.publication_handle)) continue;
    if (!in_sequence(c.sequence_number)) continue;
    ++commands_;
    const std::int64_t taken_at = now();
    std::int64_t arrived = taken_at;
    if (const std::optional<std::int64_t> a = arrivals_.find(info.publication_handle, c.sequence_number)) {
      arrived = std::min(*a, taken_at);
      round_trips_->woke(taken_at - arrived);
    }
    round_trips_->answered(c.state_sequence, arrived);
    if (taken == 0) {
      before_batch_ns_ = newest_written_ns_;
      batch_oldest_ns_ = c.controller_time_ns;
    }
    newest_written_ns_ = c.controller_time_ns;
    newest = Taken{c, guard_.take(c.motor_speed_rad_s), arrived};
    if (newest->drive.fault != CommandFault::kNone) report_fault(info.publication_handle, newest->drive.fault, c);
    ++taken;
  }
  batch_ = taken;
  if (taken > 1) passed_over_ += taken - 1;
  return newest;
}

bool Node::in_sequence(std::uint64_t sequence) {
  const std::uint64_t limit =
      o_.timing == LinkTiming::kStepped ? steps_ : realtime_limit(described_ns_, now(), period_ns_);
  const SequenceCheck::Verdict v = sequence_.check(sequence, limit);
  if (v == SequenceCheck::Verdict::kTaken) return true;
  if (v == SequenceCheck::Verdict::kEarlierRun) return false;  // the controller's last run, after our discard
  const bool back = v == SequenceCheck::Verdict::kBackwards;
  if (!std::exchange(back ? told_backwards_ : told_ahead_, true)) {
    const std::string text =
        "commands for axis " + std::to_string(o_.axis) + " from the controller: sequence number " +
        std::to_string(sequence) +
        (back ? " is not above the last one taken (" + std::to_string(sequence_.last()) + ")"
              : " is more than the controller can have sent by now (at most " + std::to_string(limit) + ")") +
        ": refused, and counted out of sequence";
    out_ << "plant     " << text << "\n" << std::flush;
    ep_.events.write(ehlc_EVENT_WARNING, run_index_, text);
  }
  return false;
}

void Node::report_fault(dds_instance_handle_t writer, CommandFault fault, const ehlc_ActuatorCommand& c) {
  for (const auto& [w, f] : faults_told_) {
    if (w == writer && f == fault) return;
  }
  faults_told_.emplace_back(writer, fault);
  std::ostringstream text;
  text << "commands for axis " << o_.axis << " from the controller: " << command_fault_name(fault) << " ("
       << c.motor_speed_rad_s << " rad/s, sequence number " << c.sequence_number << ", at step " << steps_ << "): "
       << (fault == CommandFault::kNotFinite ? "not applied, the last command stays"
                                             : "limited to " + std::to_string(limits_.max_motor_speed_rad_s) + " rad/s")
       << "; " << limits_.bad_commands_trip << " bad commands in a row hold the drive";
  out_ << "plant     " << text.str() << "\n" << std::flush;
  ep_.events.write(ehlc_EVENT_WARNING, run_index_, text.str());
}

void Node::bind_to(const dds_guid_t& controller, std::int64_t described_ns, std::int64_t period_ns) {
  writers_.bind(controller);
  described_ns_ = described_ns;
  period_ns_ = period_ns;
  steps_ = 0;
  guard_ = CommandGuard(limits_);
  faults_told_.clear();
  hold_ = HoldWatch{};
  controller_stopped_ = false;
  stopped_at_ns_ = 0;
  low_m_ = std::numeric_limits<double>::infinity();
  high_m_ = -std::numeric_limits<double>::infinity();
}

bool Node::from_bound_controller(dds_instance_handle_t writer) {
  dds_guid_t participant{};
  switch (writers_.check(ep_.commands.get(), writer, participant)) {
    case dds::WriterBinding::Seen::kBound: return true;
    case dds::WriterBinding::Seen::kNewForeign: {
      const std::string text = "commands for axis " + std::to_string(o_.axis) + " from participant " +
                               dds::guid_text(participant) + " rejected: the axis is bound to the controller of run " +
                               std::to_string(run_index_ + 1) + " (participant " + dds::guid_text(writers_.bound()) +
                               ")";
      out_ << "plant     " << text << "\n" << std::flush;
      ep_.events.write(ehlc_EVENT_WARNING, run_index_, text);
      return false;
    }
    case dds::WriterBinding::Seen::kForeign:
    case dds::WriterBinding::Seen::kGone: return false;
  }
  return false;
}

void Node::discard_commands() {
  while (take_commands()) {
  }
  commands_ = 0;
  passed_over_ = 0;
  sequence_ = SequenceCheck{};
  guard_ = CommandGuard(limits_);
  faults_told_.clear();
  told_backwards_ = told_ahead_ = false;
}

bool Node::controller_stopped() {
  bool stopped = controller_stopped_;
  for (;;) {
    void* samples[1] = {nullptr};
    dds_sample_info_t info;
    const dds_return_t n =
        dds::check(dds_take(ep_.events_in.get(), samples, &info, 1, 1), "dds_take(topic 'ehlc_event')");
    if (n == 0) break;
    const auto* e = static_cast<const ehlc_Event*>(samples[0]);
    if (info.valid_data && e->actuator_id == o_.axis && e->role == ehlc_ROLE_CONTROLLER && e->kind == ehlc_EVENT_STOP &&
        e->run_index == run_index_) {
      stopped = true;
    }
    (void)dds::check(dds_return_loan(ep_.events_in.get(), samples, n), "dds_return_loan(topic 'ehlc_event')");
  }
  controller_stopped_ = stopped;
  return stopped;
}

class Node::StampingArrivals {
 public:
  explicit StampingArrivals(Node& n) : reader_(n.ep_.commands.get()) {
    n.arrivals_.clear();
    dds_listener_t* l = dds_create_listener(&n);
    if (l == nullptr) throw std::runtime_error("dds_create_listener(topic 'ehlc_actuator_command'): out of memory");
    dds_lset_data_available(l, [](dds_entity_t r, void* self) { static_cast<Node*>(self)->stamp_arrivals(r); });
    const dds_return_t rc = dds_set_listener(reader_, l);
    dds_delete_listener(l);
    (void)dds::check(rc, "dds_set_listener(topic 'ehlc_actuator_command')");
  }
  // Waits for a call under way (dds_set_listener): none runs once it has returned.
  ~StampingArrivals() { (void)dds_set_listener(reader_, nullptr); }
  StampingArrivals(const StampingArrivals&) = delete;
  StampingArrivals& operator=(const StampingArrivals&) = delete;

 private:
  dds_entity_t reader_;
};

void Node::stamp_arrivals(dds_entity_t reader) noexcept {
  const std::int64_t t = now();
  constexpr int kMax = 8;
  std::array<ehlc_ActuatorCommand, kMax> buf{};
  std::array<void*, kMax> samples{};
  for (int i = 0; i < kMax; ++i) samples[static_cast<std::size_t>(i)] = &buf[static_cast<std::size_t>(i)];
  std::array<dds_sample_info_t, kMax> infos{};
  // Bounded: a backlog longer than this is stamped by the next delivery's call, or not at all.
  for (int round = 0; round < 4; ++round) {
    const dds_return_t n = dds_read_mask(reader, samples.data(), infos.data(), kMax, kMax, DDS_NOT_READ_SAMPLE_STATE);
    for (dds_return_t i = 0; i < n; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (infos[k].valid_data) arrivals_.stamp(infos[k].publication_handle, buf[k].sequence_number, t);
    }
    if (n < kMax) return;
  }
}

void Node::wait_for_command(std::int64_t until_ns) {
  // `until_ns` on the plant's clock; the wait in this machine's nanoseconds.
  const double rate = 1.0 + o_.clock_ppm * 1e-6;
  const auto span = static_cast<std::int64_t>(static_cast<double>(until_ns - now()) / rate);
  if (span <= 0) return;
  dds_attach_t triggered[1];
  (void)dds::check(dds_waitset_wait(ep_.waitset.get(), triggered, 1, span), "dds_waitset_wait(plant node)");
}

}  // namespace ehlc::io::plant_node
