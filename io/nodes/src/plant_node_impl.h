// Private to io/nodes: the plant node (`ehlc plant-node`, nodes/plant_node.h) for the files that
// implement it. It serves one run after another (plant_node.cpp) with the plant its runs give
// it (plant_runs.h), over its endpoints: states out, the bound controller's commands in
// (plant_streams.cpp). The drive holds itself on its own limits (plant_drive.cpp); a run is
// stepped (plant_stepped.cpp) or in real time (plant_realtime.cpp); its summary, and the
// node's, at the end (plant_summary.cpp).
#pragma once

#include <dds/dds.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "ehlc/io/base/stop.h"
#include "ehlc/io/dds/api.h"
#include "ehlc/io/dds/sequence_check.h"
#include "ehlc/io/dds/topics.h"
#include "ehlc/io/dds/transport.h"
#include "ehlc/io/files/drive_limits.h"
#include "ehlc/io/nodes/plant_node.h"
#include "ehlc/plant/actuator.h"
#include "ehlc/rt/loop_stats.h"
#include "plant_arrivals.h"
#include "plant_runs.h"

namespace ehlc::io::plant_node {

// The plant node's endpoints.
struct Endpoints {
  explicit Endpoints(const PlantNodeOptions& o);

  // Best-effort in real time, reliable in lockstep (dds::state_qos).
  static dds::Writer<ehlc_ActuatorState> state_writer(const dds::Topics& t, LinkTiming timing);
  static std::unique_ptr<dds::Qos> qos_ptr(const char* name);
  static const dds::Qos& qos(const char* name);
  template <typename T>
  static dds::Entity reader(const dds::Topics& t, const dds::Entity& topic, const char* name) {
    return {dds_create_reader(t.participant, topic.get(), qos(name).get(), nullptr),
            std::string("dds_create_reader(topic '") + name + "')"};
  }

  dds::Participant participant;
  dds::Topics topics;
  dds::Writer<ehlc_ActuatorState> states;
  dds::Entity commands;
  dds::Writer<ehlc_RunDescription> runs_out;
  dds::Entity runs_in;
  dds::Entity events_in;
  dds::EventWriter events;
  dds::Entity waitset;
  dds::Entity command_ready;
};

// Round-trip times: state k written -> the first command answering k delivered (Arrivals); and
// the loop's wake-ups, each stamped command's delivery -> taken by the loop.
class RoundTrips {
 public:
  void written(std::uint64_t sequence, std::int64_t t) { sent_[sequence % sent_.size()] = {sequence, t}; }
  void answered(std::uint64_t sequence, std::int64_t t) {
    auto& s = sent_[sequence % sent_.size()];
    if (s.sequence != sequence || s.time == 0) return;
    histogram_.record(t - s.time);
    s.time = 0;  // the first answer only
  }
  void woke(std::int64_t ns) { loop_wake_.record(ns); }
  [[nodiscard]] const rt::LatencyHistogram& histogram() const noexcept { return histogram_; }
  [[nodiscard]] const rt::LatencyHistogram& loop_wake() const noexcept { return loop_wake_; }

 private:
  struct Sent {
    std::uint64_t sequence = 0;
    std::int64_t time = 0;
  };
  std::array<Sent, 4096> sent_{};
  rt::LatencyHistogram histogram_;
  rt::LatencyHistogram loop_wake_;
};

class Node {
 public:
  Node(const PlantNodeOptions& o, StopFlag& stop, std::ostream& out);

  int serve();

  /// The plant's clock (CLOCK_MONOTONIC, or with --clock-ppm/--clock-offset-s a simulated clock
  /// of its own: another machine's, offset and off in rate). Every time of the plant's is on it.
  [[nodiscard]] std::int64_t now() const noexcept;

 private:
  // ---- the runs, one after another (plant_node.cpp)

  bool time_up();
  // `--rt`: this thread's and Cyclone's receive threads' settings, reported (PlantNodeOptions).
  void apply_realtime();
  // The controller's description of a run other than the last one served; nothing once stopped.
  std::optional<dds::ReceivedRun> await_controller(std::optional<std::uint32_t> last);
  // The drive's limits for a run's plant: from the drive file over the plant's defaults.
  [[nodiscard]] DriveLimits limits_for(const plant::ActuatorParams& p, double period_s) const;
  void serve_run(const dds::ReceivedRun& ctrl);

  // ---- the streams: states out, the bound controller's commands in (plant_streams.cpp)

  void publish(plant::Actuator& a, std::uint64_t sequence, std::uint32_t drive = 0);
  // Stepped: the last state written again, the same sample (its sensors not read again: the
  // run stays the same), when no command has answered it for kPublishAgainNs. A state can be
  // lost on its way: a writer of another participant that security admits for the axis (one
  // the controller's binding refuses) fills the controller's keep-last history of the axis's
  // instance and pushes the plant's out (`dds.Security.state-intruder` on a loaded machine: a
  // stepped run stalled until the peer timeout). The controller passes over a repeat.
  void publish_again();
  static constexpr std::int64_t kPublishAgainNs = 100'000'000;
  // A command taken, with what the drive makes of it (CommandGuard).
  struct Taken {
    ehlc_ActuatorCommand command;
    CommandGuard::Taken drive;
    std::int64_t arrived_ns;  ///< its delivery (Arrivals), else when it was taken; the plant's clock
  };
  // Takes the commands that have arrived for this axis from the bound controller, in sequence;
  // the newest, if any. The older ones taken with it were passed over (counted: they were not
  // lost). Each is checked by the drive (its faults counted, the first of each kind named).
  std::optional<Taken> take_commands();
  // The bound controller's commands in sequence: numbered from 0 each run, one per tick, so at
  // most one per period since the run's description came (real time), or one per state (stepped).
  bool in_sequence(std::uint64_t sequence);
  // The first command of each kind of fault from each writer, named on stdout and as an event.
  void report_fault(dds_instance_handle_t writer, CommandFault fault, const ehlc_ActuatorCommand& c);
  // Everything of the run's own starts here: its controller (the participant that wrote the run
  // description the plant serves: any other writer of commands for this axis is rejected, named
  // once; exclusive ownership would be failover, not this, docs/dds.md), the numbers of its
  // commands, the drive's checks and hold.
  void bind_to(const dds_guid_t& controller, std::int64_t described_ns, std::int64_t period_ns);
  bool from_bound_controller(dds_instance_handle_t writer);
  // Before the run's first state: what is left of an earlier run, counted as nothing.
  void discard_commands();
  // The controller's stop event for the current run has come (remembered for the run).
  bool controller_stopped();
  void wait_for_command(std::int64_t until_ns);
  // Real time: the listener that stamps each command's delivery (Arrivals), for the run.
  class StampingArrivals;
  // On Cyclone's receive thread, in the listener: the commands it has just delivered, stamped
  // (read, not taken: the loop takes them). No exception leaves it.
  void stamp_arrivals(dds_entity_t reader) noexcept;

  // ---- the drive: its contract, its limits and its hold (plant_drive.cpp)

  // The drive's contract (docs/dds.md): the motor follows the speed command in every mode (as
  // the drive limits it); COMMAND_BRAKE closes the load-holding valve, the others open it. A
  // command that is not finite changes nothing: the last one stays.
  void apply(plant::Actuator& a, const Taken& t);
  // Whether a command leaves the drive at rest: COMMAND_BRAKE at pump speed 0, which is the
  // watchdog's own hold (the last command of every safe stop, rt/safety.h).
  [[nodiscard]] static bool at_rest(const Taken& t) noexcept;
  // The command watchdog's expiry, at step `steps_`: a drive left at rest by its controller's
  // last command (at_rest_) is not held, as there is nothing to hold that the command has not
  // (a controller that ends its run slowly: its stop event later than the watchdog); it is held
  // if a command to move comes after that silence, for the rest of the run (resting_silent_,
  // at_command). Any other drive is held.
  void watchdog_expired(plant::Actuator& a);
  // A command taken while the drive is not held: applied, unless it is one to move after a
  // silence at rest longer than the watchdog, which holds the drive instead.
  void at_command(plant::Actuator& a, const Taken& t);
  // The drive's hold, whatever its cause: the pump at zero, the load-holding valve closed, an
  // EVENT_TRIP, and DRIVE_HELD in every state from now on; nothing restarts it within the run.
  void hold(plant::Actuator& a, const char* cause, const std::string& why);
  [[nodiscard]] bool held() const noexcept { return hold_.active(); }
  void watchdog_hold(plant::Actuator& a);
  void command_hold(plant::Actuator& a);
  // The drive's own measurement (the simulator's state, not the sensor card's noisy frame)
  // against its window, speed and braking distance; after a hold, the load watched.
  void watch_motion(plant::Actuator& a);

  // ---- the stepped run (plant_stepped.cpp)

  // Stepped: state k out, the command answering k in, one period, state k+1 out; past the run's
  // last tick, the controller's safe stop, until its stop event.
  void serve_stepped(plant::Actuator& a, const dds::RunInfo& d);

  // ---- the real-time run (plant_realtime.cpp)

  // Realtime: its own clock; the command switches at the instant it arrives. The command
  // watchdog (armed by the first command) closes the load-holding valve with the pump at zero,
  // and the plant stays so for the rest of the run: no automatic restart when commands return.
  void serve_realtime(plant::Actuator& a, const dds::RunInfo& d);
  // Whether the real-time run is over, asked every 64 periods: the node's time is up, or its
  // controller has stopped. A held drive goes on holding (and the report measures the load's
  // drift) until the run's planned end, kHeldAfterStop at most after the controller's stop, or
  // until its controller describes the next run.
  static constexpr std::int64_t kHeldAfterStop = 30'000'000'000;
  bool run_over(std::int64_t silent_ns);
  // The wait of `ns` before the batch just taken, its last command `newest`. The ages from the
  // take's end: the take, one sample at a time, may pick up a command written while it ran (after
  // the wait ended), as the receive thread delivers a backlog.
  void note_gap(std::int64_t ns, double at_s, const ehlc_ActuatorCommand& newest) noexcept;

  // ---- the summaries (plant_summary.cpp)

  // The run's summary: its commands, the drive's holds, where the piston went, the longest
  // waits between commands.
  void report_run(const std::string& name, const plant::Actuator& a);
  // The node's end: the round-trip histogram (--latency-out), why it stopped.
  int finish(int status);

  const PlantNodeOptions& o_;
  StopFlag& stop_;
  std::ostream& out_;
  OwnRuns own_;
  Endpoints ep_;
  std::chrono::steady_clock::time_point started_;
  std::int64_t clock_origin_ns_ = 0;  // CLOCK_MONOTONIC at the node's start, where its clock is set
  std::unique_ptr<RoundTrips> round_trips_;
  Arrivals arrivals_;
  std::uint32_t run_index_ = 0;
  std::uint64_t steps_ = 0;
  std::uint64_t commands_ = 0;
  std::uint64_t passed_over_ = 0;  ///< taken with a newer one, not applied
  dds::WriterBinding writers_;     ///< the run's controller, and the other command writers seen
  SequenceCheck sequence_;         ///< the bound controller's commands
  bool told_backwards_ = false, told_ahead_ = false;
  std::int64_t described_ns_ = 0;  ///< when the run's description came: no command numbered before
  std::int64_t period_ns_ = 0;
  std::string drive_text_;  ///< the drive file (--drive), read once
  DriveLimits limits_;      ///< the run's
  CommandGuard guard_{limits_};
  std::vector<std::pair<dds_instance_handle_t, CommandFault>> faults_told_;  ///< named once per writer and kind
  HoldWatch hold_;
  double low_m_ = 0.0, high_m_ = 0.0;  ///< the run's lowest and highest
  bool controller_stopped_ = false;
  std::int64_t stopped_at_ns_ = 0;            ///< when a held run's controller was seen stopped
  std::optional<dds::ReceivedRun> next_run_;  ///< described while a held run went on
  std::uint64_t watchdog_trips_ = 0;
  ehlc_ActuatorState last_state_{};      ///< the last state written (publish)
  std::uint64_t published_again_ = 0;    ///< stepped: states written again (publish_again)
  bool at_rest_ = false;                 ///< the last command applied left the drive at rest (at_rest)
  bool resting_silent_ = false;          ///< the watchdog expired at rest: a command to move holds the drive
  std::optional<plant::Actuator> kept_;  ///< service mode: the actuator of every run
  dds_guid_t last_writer_{};             ///< the controller of the last run served
  std::uint64_t batch_ = 0;              ///< the commands the last take_commands took
  std::int64_t batch_oldest_ns_ = 0;     ///< the controller's clock when it wrote the first of them
  std::int64_t before_batch_ns_ = 0;     ///< the controller's clock when it wrote the last one before them
  std::int64_t newest_written_ns_ = 0;   ///< the controller's clock when it wrote the newest taken
  struct Gap {                           // a wait between two commands taken, in real time
    std::int64_t ns = 0;                 ///< how long
    double at_s = 0.0;                   ///< the plant's time at its end
    /// On the controller's clock (the commands' controller_time_ns), never against the plant's,
    /// which may be another: the first command ending the gap was written this long after the
    /// last one before it (about a period: written on time and held back on the way; about the
    /// gap: written late), and the commands ending it over this span.
    std::int64_t written_after_ns = 0;
    std::int64_t written_over_ns = 0;
    std::uint64_t count = 0;     ///< how many
    std::uint64_t sequence = 0;  ///< the last one's sequence number
  };
  std::array<Gap, 3> gaps_{};  ///< the run's three longest, longest first
  double u_ = 0.0;             // the pump speed being applied
};

}  // namespace ehlc::io::plant_node
