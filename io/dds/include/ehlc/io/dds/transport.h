// The pieces both DDS nodes are built from (the controller, io/nodes/controller_node.h; the plant,
// io/nodes/plant_node.h): every topic of the table on one participant, the conversions between the
// topic types and the runtime's signals, the run description both nodes compare before tick 0,
// events, the controller's transport for its I/O thread, and matching with a known peer.
//
// None of this is for the fast thread (docs/dds.md).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "ehlc.h"
#include "ehlc/control/signals.h"
#include "ehlc/io/dds/api.h"
#include "ehlc/io/dds/io_pump.h"
#include "ehlc/io/dds/sequence_check.h"
#include "ehlc/io/files/plant_config.h"
#include "ehlc/rt/spsc_ring.h"

namespace ehlc::io::dds {

/// Every topic of the table (dds/topics.h) on one participant.
struct Topics {
  explicit Topics(dds_entity_t participant);
  dds_entity_t participant;
  Entity state, command, setpoint, telemetry, loop_statistics, rule_base, run, event, axis_request;
};

/// The QoS of the table for topic `name`'s readers and writers.
void topic_qos(const std::string& name, Qos& qos);

/// The state topic's QoS for a run's timing: the table's (reliable) in lockstep, where one lost
/// state would stall the run; best-effort in real time, where a state that came late is worth
/// less than the next one, and a retransmission would only queue it behind that one. A
/// best-effort reader matches a reliable writer too; a reliable reader does not match a
/// best-effort writer (the nodes compare their timing before they wait for each other).
void state_qos(LinkTiming timing, Qos& q);

/// A writer or reader with the table's QoS for its topic.
template <typename T>
Writer<T> make_writer(const Topics& t, const Entity& topic, const std::string& name) {
  Qos q;
  topic_qos(name, q);
  return Writer<T>(t.participant, topic, q, name);
}

// ---- conversions

ehlc_ActuatorState to_state(std::uint16_t axis, const control::SensorFrame& f) noexcept;
control::SensorFrame to_frame(const ehlc_ActuatorState& s) noexcept;
ehlc_ActuatorCommand to_command(std::uint16_t axis, std::uint64_t state_sequence, std::int64_t time_ns,
                                const control::Command& c) noexcept;
control::Command to_command(const ehlc_ActuatorCommand& c) noexcept;
TimedSetpoint to_setpoint(const ehlc_Setpoint& s) noexcept;

// ---- the run description

/// FNV-1a, 64 bits.
std::uint64_t fnv1a(std::string_view bytes, std::uint64_t hash = 0xcbf29ce484222325ULL) noexcept;
/// Of the simulated plant's parameters, drift and sensor noise, field by field.
std::uint64_t parameter_hash(const plant::ActuatorParams& p, const plant::ActuatorDrift& d,
                             const plant::SensorNoise& n) noexcept;

/// ehlc_RunDescription as a value.
struct RunInfo {
  std::uint16_t role = ehlc_ROLE_CONTROLLER;
  std::uint32_t run_index = 0;
  std::uint32_t run_count = 1;
  std::string scenario_name;
  std::string run_name;
  std::string scenario_text;  ///< the controller's only
  std::uint64_t scenario_hash = 0;
  double time_scale = 1.0;
  std::uint64_t parameter_hash = 0;
  std::uint64_t seed = 1;
  std::int64_t period_ns = 0;
  double substep_s = 0.0;
  std::uint64_t ticks = 0;
  double initial_position_m = 0.0;
  LinkTiming timing = LinkTiming::kStepped;
};

/// The fields in which the plant's description `plant` differs from the controller's, each as
/// "period_ns (controller 1000000, plant 100000)"; empty when they agree. The scenario text and
/// the role are not compared.
std::vector<std::string> differences(const RunInfo& controller, const RunInfo& plant);

/// Writes `d` as axis `axis`'s description of its role.
void write_run(Writer<ehlc_RunDescription>& w, std::uint16_t axis, const RunInfo& d);
/// Disposes the writer's description of `role` on `axis` (the run is over): a reader that joins
/// later, or takes it late, finds no run to serve.
void dispose_run(Writer<ehlc_RunDescription>& w, std::uint16_t axis, std::uint16_t role);

/// A description read, with the participant of its writer.
struct ReceivedRun {
  RunInfo info;
  dds_guid_t writer_participant{};
};

/// Takes the descriptions on `reader` (a reader of ehlc_run) and returns the newest one of axis
/// `axis` and role `role`, if one arrived; with `alive_only`, only a run its writer has not
/// disposed since (dispose_run: the run is over).
std::optional<ReceivedRun> take_run(dds_entity_t reader, std::uint16_t axis, std::uint16_t role,
                                    bool alive_only = false);
/// The same, every one that arrived, oldest first.
std::vector<ReceivedRun> take_runs(dds_entity_t reader, std::uint16_t axis, std::uint16_t role,
                                   bool alive_only = false);

// ---- events

/// Events of one node on the event topic, numbered from 0.
class EventWriter {
 public:
  EventWriter(const Topics& t, std::uint16_t axis, std::uint16_t role);
  void write(ehlc_EventKind kind, std::uint32_t run_index, const std::string& text);

 private:
  Writer<ehlc_Event> writer_;
  std::uint16_t axis_;
  std::uint16_t role_;
  std::atomic<std::uint64_t> sequence_{0};  // written from the telemetry thread and the controller's watcher
};

// ---- matching

/// Whether `endpoint` (a writer when `writer`, else a reader) is matched with an endpoint of
/// the participant `peer`.
bool matched_with(dds_entity_t endpoint, bool writer, const dds_guid_t& peer);

/// Waits until every endpoint in `writers` and `readers` is matched with `peer`, or throws
/// DdsError naming `what` after `timeout`; calls `meanwhile` (when given) at each look.
void wait_matched(const std::vector<dds_entity_t>& writers, const std::vector<dds_entity_t>& readers,
                  const dds_guid_t& peer, std::chrono::milliseconds timeout, const std::string& what,
                  const std::function<void()>& meanwhile = {});

/// A participant's GUID as 32 hex digits, as the nodes name peers in their events.
std::string guid_text(const dds_guid_t& g);

// ---- binding a stream to the run's peer

/// Which writers of one reader belong to the participant a run is bound to (its peer in the
/// handshake): each writer's participant is looked up once (the reader's matched-publication
/// data) and remembered by the writer's instance handle. Used by the plant for commands and by
/// the controller for states; not for the fast thread.
class WriterBinding {
 public:
  enum class Seen : std::uint8_t {
    kBound,       ///< the bound participant's writer (or any writer, with the binding off)
    kForeign,     ///< another participant's, seen before
    kNewForeign,  ///< another participant's, seen for the first time: name it
    kGone,        ///< no longer matched: nothing to bind it to (refused, not named)
  };
  /// Binds to `participant` and forgets the writers seen before. `enforce` false takes every
  /// writer (a test seam: what the binding keeps out shows when it is off).
  void bind(const dds_guid_t& participant, bool enforce = true);
  /// `writer` of `reader`: whose it is; for a foreign writer its participant in `participant`.
  Seen check(dds_entity_t reader, dds_instance_handle_t writer, dds_guid_t& participant);
  [[nodiscard]] const dds_guid_t& bound() const noexcept { return bound_; }
  /// Writers of other participants seen since bind().
  [[nodiscard]] std::uint32_t foreign_writers() const noexcept { return foreign_writers_; }

 private:
  static constexpr std::size_t kRemembered = 256;  // beyond: looked up each time, never named again
  dds_guid_t bound_{};
  bool enforce_ = true;
  std::vector<std::pair<dds_instance_handle_t, bool>> writers_;  // handle, bound?
  std::uint32_t foreign_writers_ = 0;
};

/// What the controller's transport noticed in the state stream, for a thread that may block to
/// tell (stdout, an event): the first sample of each foreign writer, and the first sample out
/// of sequence of each kind, per run.
struct StreamNotice {
  enum class Kind : std::uint8_t { kForeignWriter, kBackwards, kAhead };
  Kind kind = Kind::kForeignWriter;
  dds_guid_t participant{};  ///< kForeignWriter: the writer's participant
  std::uint64_t sequence = 0;
  std::uint64_t bound = 0;    ///< kBackwards: the last number taken; kAhead: the limit it passed
  std::int64_t taken_ns = 0;  ///< when the I/O thread took it
};

/// One run's state stream at the controller, read after the I/O thread has stopped.
struct StateStream {
  SequenceCheck sequence;             ///< the bound plant's states: taken, lost, out of sequence
  std::uint64_t foreign = 0;          ///< states for the axis from other participants, refused
  std::uint32_t foreign_writers = 0;  ///< the writers of those
};

/// A run's binding of the state stream: whose states the controller takes, and what bounds
/// their sequence numbers (the plant starts each run's from 0).
struct StateBinding {
  dds_guid_t plant{};   ///< the participant that wrote the plant's run description
  bool enforce = true;  ///< false: any participant's states are taken (NodeOptions::bind_states)
  LinkTiming timing = LinkTiming::kStepped;
  /// Realtime: when the controller's description went out; the plant cannot have started the
  /// run, nor numbered a state, before (realtime_limit). Stepped: state k+1 comes only after
  /// command k, so the commands written bound it.
  std::int64_t since_ns = 0;
  std::int64_t period_ns = 0;
};

// ---- the controller's transport

/// States of one axis from the state topic, commands to the command topic; the I/O thread's
/// transport (dds/io_pump.h). Waits on a waitset for state data (or its guard condition). In
/// real time the state thread takes states while the command thread writes commands: the two
/// sides share no member but the entities, and Cyclone's calls are thread-safe.
class ControllerTransport final : public Transport {
 public:
  /// With `setpoints`, it also reads the axis's setpoints from the setpoint topic. `timing`
  /// sets the state reader's reliability (state_qos).
  ControllerTransport(const Topics& t, std::uint16_t axis, bool setpoints = false,
                      LinkTiming timing = LinkTiming::kStepped);
  void wait_until(std::int64_t until_ns) override;
  void take_states(const std::function<void(const control::SensorFrame&)>& on) override;
  void write_command(const CommandSample& c) override;
  void take_setpoints(const std::function<void(const TimedSetpoint&)>& on) override;
  /// Triggers the waitset's guard condition: the wait returns (the stop).
  void interrupt() override;
  /// A data-available listener on the state reader, called on Cyclone's receive thread (best
  /// effort data is delivered there, synchronously), and the reader's condition off the
  /// waitset; stop_calling_on_states removes the listener (dds_set_listener waits for a call in
  /// progress) and puts the condition back.
  bool call_on_states(std::function<void()> on_data) override;
  void stop_calling_on_states() override;
  /// Drops every state waiting (before a run starts).
  void discard_states();
  /// Before a run's I/O thread starts: takes states from `b.plant` alone, numbers the run's
  /// commands from 0 again, and counts the run's stream from nothing.
  void bind(const StateBinding& b);
  /// The next notice, if any (one thread at a time other than the I/O thread: the watcher).
  std::optional<StreamNotice> pop_notice() noexcept { return notices_.try_pop(); }
  /// The run's stream, after the I/O thread has stopped.
  [[nodiscard]] StateStream stream() const noexcept;

  [[nodiscard]] dds_entity_t state_reader() const noexcept { return states_.entity().get(); }
  [[nodiscard]] dds_entity_t command_writer() const noexcept { return commands_.entity().get(); }

 private:
  void take_state(const ehlc_ActuatorState& s, const dds_sample_info_t& info,
                  const std::function<void(const control::SensorFrame&)>& on);
  void notice(const StreamNotice& n) noexcept { (void)notices_.try_push(n); }  // full: the counts still say it

  std::uint16_t axis_;
  std::uint64_t command_sequence_ = 0;  // the I/O thread's: the run's commands, from 0
  StateBinding binding_;
  WriterBinding writers_;           // the I/O thread's, once the run's pump runs
  SequenceCheck sequence_;          // the I/O thread's
  std::uint64_t foreign_ = 0;       // the I/O thread's
  bool noticed_backwards_ = false;  // the first of each kind per run is told
  bool noticed_ahead_ = false;
  rt::SpscRing<StreamNotice, 64> notices_;  // the I/O thread -> the watcher
  Reader<ehlc_ActuatorState> states_;
  Writer<ehlc_ActuatorCommand> commands_;
  std::optional<Reader<ehlc_Setpoint>> setpoints_;
  Entity waitset_;
  Entity condition_;
  Entity interrupt_;                 // a guard condition on the waitset
  Entity setpoint_condition_;        // with a setpoint reader: its read condition, on the waitset
  std::function<void()> on_states_;  // call_on_states's, called by the listener
};

}  // namespace ehlc::io::dds
