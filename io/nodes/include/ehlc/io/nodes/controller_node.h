// The controller as a DDS node (`ehlc run --dds`): the runtime (rt/) against a plant that is
// another participant, one run at a time. Each run starts on an enable (axis_session.h: the
// session's own with --enable auto, the operator's on ehlc_axis_request with --enable
// request), and every request is answered on ehlc_event. Per run it publishes its run description, waits for
// the plant's and refuses a mismatch, waits until the plant's endpoints have matched, starts
// its I/O thread (dds/io_pump.h) and runs the ticks; meanwhile it publishes telemetry (every
// tick up to 1 kHz, decimated above), the loop statistics once a second, the rule-base
// information of every snapshot, and events. The fast thread never calls a dds_* function.
//
//   stepped   rt's lockstep: tick t waits for state t; bit-identical to the in-process run.
//   realtime  rt's real-time loop, tick 0 phased `phase_offset_ns` after the first state's
//             arrival; each tick starts when its own state has arrived, that phase its latest
//             start (or, with --tick phase, at that phase, to find a fresh state waiting).
#pragma once

#include <dds/dds.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <memory>

#include "ehlc/io/base/stop.h"
#include "ehlc/io/dds/io_pump.h"
#include "ehlc/io/dds/transport.h"
#include "ehlc/io/nodes/axis_session.h"
#include "ehlc/io/rig/compensation_runtime.h"
#include "ehlc/rt/realtime_setup.h"
#include "ehlc/rt/safety.h"

namespace ehlc::io::dds {

struct NodeOptions {
  dds_domainid_t domain = 0;
  std::uint16_t axis = 1;  ///< the actuator id
  LinkTiming timing = LinkTiming::kStepped;
  /// Telemetry every this many ticks; 0: every tick up to 1 kHz, one per millisecond above.
  std::uint32_t telemetry_every = 0;
  /// Realtime: the tick's start after its state's expected arrival; with TickStart::kArrival its
  /// latest start (a state later than that is a sensor miss, as at the fixed phase).
  std::int64_t phase_offset_ns = 200'000;
  /// Realtime: each tick starts as soon as its own state has arrived (PlantLink::tick_on_arrival),
  /// or at the phase offset (the fixed phase). bench_dds measures both (docs/dds.md).
  TickStart tick = TickStart::kArrival;
  double max_seconds = 0.0;                        ///< wall-clock limit of the whole node; 0: none
  std::chrono::milliseconds peer_timeout{20'000};  ///< for the peer's description and endpoints
  std::int64_t poll_ns = 20'000;                   ///< stepped: the I/O thread's command poll
  /// Follow the setpoint topic (ehlc_setpoint) rather than the scenario's reference, which is
  /// followed until the first setpoint arrives. A run that does is not reproducible.
  bool setpoint_topic = false;
  /// Who enables each run: the session itself, or an operator's request (axis_session.h).
  EnableMode enable = EnableMode::kAuto;
  /// Take states only from the participant that wrote the plant's run description in the
  /// handshake (docs/dds.md, "One plant per run"). false is a test seam, never a user's
  /// setting: it shows what the binding keeps out.
  bool bind_states = true;
  /// The I/O command thread's placement when the run has the real-time setup (`--rt`):
  /// SCHED_FIFO 70 on CPU 1, beside the fast thread that wakes it (80, so never preempted by
  /// it): the command is written as soon as the tick sleeps, with no wake-up across CPUs. On
  /// CPU 0 the added latency p99 read 41-64 us in bench_dds's runs of 2026-12-25, on CPU 1
  /// 14-24 us (docs/deploy.md).
  rt::ThreadRealtimeConfig io_thread{.enabled = true, .fifo = true, .priority = 70, .cpu = 1, .lock_memory = false};
  /// Realtime with `--rt`: the I/O state thread (the waitset on the state reader, the handoff
  /// to the fast thread) at SCHED_FIFO 62 on CPU 0: above the IRQ threads (50) and a neighbour's
  /// real-time work (bench_dds's synthetic load at 55 starved it at 55: 40 % of the ticks missed
  /// their state), below Cyclone's receive threads (65): the receive thread that signals the
  /// waitset holds the reader's locks until it has delivered the sample; a waiter above it on the
  /// same CPU would preempt it there and block on them.
  rt::ThreadRealtimeConfig io_state_thread{
      .enabled = true, .fifo = true, .priority = 62, .cpu = 0, .lock_memory = false};
  /// With `--rt`: Cyclone's receive threads (every state and request comes through them) at
  /// SCHED_FIFO this, below the I/O command thread, above the state thread, the slow threads
  /// and a NIC's IRQ threads (50); on CPU 0 as all of Cyclone's. 0: as Cyclone created them
  /// (normal priority).
  int receive_priority = 65;
  /// Realtime: who hands each state to the fast thread (io_pump.h): the state thread, or
  /// Cyclone's receive thread that delivered it, a wake-up fewer.
  StateHandoff state_handoff = StateHandoff::kReceiveThread;
};

/// A participant on CPU 0 created by a normal-priority thread, so that Cyclone's threads inherit
/// that (never the fast thread's SCHED_FIFO or CPU), with 1 MiB default thread stacks.
Participant make_node_participant(dds_domainid_t domain);

/// Cyclone's receive threads of this process ("recv", "recvUC", "recvMC", by name in
/// /proc/self/task) at SCHED_FIFO `priority`, read back from the kernel (sched_getscheduler):
/// what took effect and what did not, with the reason (not privileged: EPERM).
rt::RealtimeReport raise_receive_threads(int priority);

/// What one run over DDS adds to the runtime's result.
struct LinkReport {
  PumpStats pump;
  StateStream stream;  ///< the bound plant's states: lost, out of sequence; other writers' refused
  std::uint64_t state_overflows = 0;
  std::uint64_t command_overflows = 0;
  std::uint64_t states_skipped = 0;
  std::uint64_t telemetry_written = 0;
  bool ended_early = false;         ///< stopped (signal, limit, lost plant) before its last tick
  bool on_arrival = false;          ///< realtime ticks on their state's arrival (TickStart::kArrival)
  std::uint64_t arrival_ticks = 0;  ///< of those, the ticks that started on it (the rest at the deadline)
  const char* stop_reason = nullptr;
};

/// A test seam: the boundary the runtime drives, given the link (default: the link itself).
using LinkWrapper = std::function<rt::PlantIo&(rt::PlantIo& link)>;

class Controller {
 public:
  Controller(const NodeOptions& options, StopFlag& stop);
  ~Controller();
  Controller(const Controller&) = delete;
  Controller& operator=(const Controller&) = delete;

  /// Before each run: returns once the run may start (its enable: at once with --enable auto,
  /// on an operator's request with --enable request, meanwhile answering every request on
  /// ehlc_event and telling `out`), or once the stop flag is set. With --enable auto after a
  /// trip or a stop request it sets the stop flag: no run starts again.
  /// `beat`, when given, is called every 5 ms while it waits (a service's watchdog, io/service).
  void await_enable(const std::string& run_name, std::ostream& out, const std::function<void()>& beat = {});
  [[nodiscard]] const AxisSession& session() const noexcept;
  /// Between runs (a service's learning requests, taken before its next segment).
  [[nodiscard]] AxisSession& session() noexcept;

  /// Runs `run` (its description filled in but for role and timing) against the plant; the
  /// axis must be enabled (await_enable; std::logic_error if not). The
  /// runtime's mode follows the timing: stepped runs in lockstep (or the serial cycle as
  /// configured), realtime in real time. Throws std::runtime_error naming the fields on a
  /// description mismatch, DdsError when the plant does not answer. `snapshots`, when given,
  /// is called after the rule-base topic's sample with each snapshot (on the learner thread:
  /// a checkpoint's handoff, checkpoint.h). `axis`, when given, is the run's control (a
  /// service's, whose watchdog reads its heartbeat); else the run makes its own.
  CompensationResult run(RunInfo run, const control::CompensationLaw& law, const fuzzy::RuleBase& model,
                         rt::RuntimeConfig config, rt::SetpointSource& setpoints,
                         const rt::RecordSink<control::CompensationSample>& sink, std::ostream& out,
                         const LinkWrapper& wrap = {}, const rt::SnapshotSink<fuzzy::RuleBase>& snapshots = {},
                         rt::AxisControl* axis = nullptr);
  [[nodiscard]] const LinkReport& last_report() const noexcept;
  /// The warning of its start when it runs without DDS Security beyond loopback (dds/exposure.h;
  /// also written as an EVENT_WARNING); empty otherwise.
  [[nodiscard]] const std::string& exposure_warning() const noexcept;
  [[nodiscard]] LinkTiming timing() const noexcept;
  /// Whether a plant's state writer for this domain is matched by the node's state reader (a
  /// plant node is up); between runs, as a service waits for its plant.
  [[nodiscard]] bool plant_matched() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ehlc::io::dds
