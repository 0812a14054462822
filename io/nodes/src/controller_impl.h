// Private to io/nodes: the controller node's state (Controller::Impl), for the files that
// implement it. Before each run the main thread awaits its enable (controller_node.cpp), then
// the handshake binds the run to its plant (controller_binding.cpp); during the run the watcher
// thread answers requests and tells what the I/O thread noticed (controller_watch.cpp), and the
// runtime's observers publish what it reports (controller_publish.cpp).
#pragma once

#include <dds/dds.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "ehlc/io/base/stop.h"
#include "ehlc/io/dds/api.h"
#include "ehlc/io/dds/io_pump.h"
#include "ehlc/io/dds/topics.h"
#include "ehlc/io/dds/transport.h"
#include "ehlc/io/nodes/axis_session.h"
#include "ehlc/io/nodes/controller_node.h"
#include "ehlc/io/rig/compensation_runtime.h"

namespace ehlc::io::dds {

struct Controller::Impl {
  Impl(const NodeOptions& o, StopFlag& s);

  static Reader<ehlc_AxisRequest> make_request_reader(const Topics& t);
  static Entity make_run_reader(const Topics& t);

  // ---- the axis session: requests and the enable (controller_node.cpp)

  static std::optional<AxisRequest> request_of(ehlc_AxisRequestKind k) noexcept;

  // Takes the requests for this axis, answers each with answer_for(request) on ehlc_event
  // ("request enable #7 from ...: accepted, ..."), answer_for(kind, sample), and to `out` when there is one; returns
  // the requests taken. Any thread but the fast one (the main thread, the watcher).
  template <typename AnswerFor>
  int take_requests(std::uint32_t index, std::ostream* out, AnswerFor&& answer_for) {
    int taken = 0;
    while (requests.take_each([&](const ehlc_AxisRequest& r) {
      if (r.actuator_id != options.axis) return;
      ++taken;
      const std::optional<AxisRequest> kind = request_of(r.request);
      const RequestAnswer a = kind ? answer_for(*kind, r) : RequestAnswer{false, {}, {}, "refused: an unknown request"};
      const std::string text = std::string("request ") + (kind ? axis_request_name(*kind) : "?") + " #" +
                               std::to_string(r.request_id) + " from " + (r.origin != nullptr ? r.origin : "?") + ": " +
                               (a.accepted ? "accepted: " : "") + a.text;
      events.write(a.accepted ? ehlc_EVENT_STATE : ehlc_EVENT_WARNING, index, text);
      if (out != nullptr) *out << "axis      " << text << "\n" << std::flush;
    }) > 0) {
    }
    return taken;
  }

  // kRequest: waits for the run's enable, answering requests; kAuto: the session's own enable,
  // none after a trip or a stop request (the stop flag set instead).
  void await_enable(const std::string& name, std::ostream& out, const std::function<void()>& beat);
  // Whether the stop flag is set, setting it when the node's time is up.
  bool time_up() const;

  // ---- the handshake: the run bound to its plant (controller_binding.cpp)

  // Our description, the plant's (refused on a mismatch), the plant's endpoints matched; the
  // state stream bound to the participant that wrote the plant's description.
  void handshake(const RunInfo& d);
  // The plant's description of run `index`, or DdsError after the peer timeout.
  ReceivedRun await_plant(std::uint32_t index);
  // Until the plant's endpoints have matched ours (by participant), refusing the run if another
  // participant answers it as its plant meanwhile, and once more after.
  void await_matched(const ReceivedRun& plant);
  // Two participants answered the run as its plant (two plant nodes for one axis, or a stranger
  // that answered too): the run is refused, naming both, rather than bound to either.
  void refuse_second_plant(const ReceivedRun& first, const ReceivedRun& second);

  // ---- the watcher, during a run (controller_watch.cpp)

  // Stops the link when the plant has sent no state for the peer timeout (the plant is gone);
  // the node's time up asks the axis for its orderly stop (as a signal does, through the flag).
  // Answers requests: a stop asks `axis` for its orderly stop (with --enable auto it ends the
  // session, as a signal does); an enable or a reset is refused while the run is under way.
  void watch(PlantLink& link, const IoPump& pump, const std::atomic<bool>& done, rt::AxisControl& axis,
             std::uint32_t index, std::ostream& out);
  // During a run: a participant other than the run's plant answering the run as its plant (a
  // plant node that came back, a stranger) is named once; the run stays bound to its plant, and
  // the other's states are refused as foreign.
  void watch_for_second_plant(std::uint32_t index, std::ostream& out);
  // What the I/O thread noticed in the state stream (StreamNotice), on stdout and as a warning
  // event: the first sample of each foreign writer, the first out of sequence of each kind.
  void tell_notices(std::uint32_t index, std::ostream& out);

  // ---- what the runtime reports, published (controller_publish.cpp)

  // What the runtime hands on: records to `sink` and, decimated, to the telemetry topic; loop
  // statistics; each snapshot's rule-base information (on the learner thread).
  rt::RunObservers<control::CompensationSample, fuzzy::RuleBase> observers(
      const rt::RecordSink<control::CompensationSample>& sink, double period_s, std::uint32_t every, std::ostream& out,
      const rt::SnapshotSink<fuzzy::RuleBase>& also);
  // Rules that changed (null or not, or their conclusion) since the last snapshot.
  std::uint32_t rules_changed(const fuzzy::RuleBase& rb);

  // ---- the run (controller_node.cpp)

  // Tick 0's time: the phase offset after a state's arrival, the plant's clock placed by the
  // earliest of the first IoPump::kArrivals arrivals (the one least delayed; a state the I/O
  // thread took late, or that queued during the handshake, only places it later).
  // With the tick on arrival the same instant is the latest start, and `first_sequence` is
  // the plant's sequence number due at tick 0.
  std::int64_t phase(const PlantLink& link, const IoPump& pump, std::int64_t period_ns, const std::string& run,
                     std::uint64_t& first_sequence) const;
  // The run's start event.
  void announce(const RunInfo& d, std::int64_t period_ns);
  // Cyclone's receive threads at their real-time priority (`--rt`): every state comes through
  // them. Printed and published before the first state; a refusal with `--require-rt` ends the
  // run before it starts.
  void raise_receive(std::uint32_t run, bool require, std::ostream& out);
  // After the run: the I/O thread's real-time setup as events, the link's report, the stop event.
  void finish(const RunInfo& d, const CompensationResult& result, const IoPump& pump, const PlantLink& link,
              std::ostream& out);

  NodeOptions options;
  StopFlag& stop;
  Participant participant;
  Topics topics;
  ControllerTransport transport;
  Writer<ehlc_ControllerTelemetry> telemetry;
  Writer<ehlc_LoopStatistics> statistics;
  Writer<ehlc_RuleBaseInfo> rule_base;
  Writer<ehlc_RunDescription> run_writer;
  Entity run_reader;
  Reader<ehlc_AxisRequest> requests;
  EventWriter events;
  AxisSession session;  // the main thread's
  std::chrono::steady_clock::time_point started;
  LinkReport report;
  std::vector<std::uint8_t> previous_null;  // the learner thread's: the last snapshot's null rules
  std::vector<double> previous_value;
  std::uint32_t run_index = 0;       // the run under way, for its events
  std::uint32_t next_index = 0;      // the run to come, for the events before it
  std::uint32_t skipped_unsent = 0;  // the telemetry thread's: skipped ticks not yet published
  std::string exposure;              // the start's warning: unsecured beyond loopback (dds/exposure.h)
  dds_guid_t bound_plant{};          // the run's plant (the handshake's), for the notices
  bool told_second_plant = false;    // the watcher's: a second plant answering the run, named once
  std::mutex out_mutex;              // `out` during a run: the watcher's notices, the runtime's report
};

}  // namespace ehlc::io::dds
