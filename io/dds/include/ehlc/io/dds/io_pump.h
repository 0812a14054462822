// A plant in another process, as the runtime's plant boundary sees it: the fast thread reads
// states from one lock-free ring and writes commands to another; an I/O thread on the other
// core moves them to and from a transport (DDS in io/dds/transport.h, an in-process fake in the
// TSan test). The fast thread never calls the transport: Cyclone's dds_write takes about ten
// mutexes and dds_take three, shared with its normal-priority threads (docs/dds.md).
//
//   stepped    the plant advances one period per command (ehlc plant-node --timing stepped):
//              tick t waits for state t, so a run over the transport is bit-identical to the
//              in-process lockstep run. Only with rt's kLockstep, which may wait.
//   realtime   the plant runs on its own clock: each tick takes the newest state that has
//              arrived; a tick without a fresh one is a sensor miss and the last state is held
//              (the runtime counts it). The tick starts at its instant on the loop's schedule
//              (the fixed phase), or, with tick_on_arrival(), as soon as its own state is there,
//              that instant being the latest start (wait_from_rt).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <thread>

#include "ehlc/control/signals.h"
#include "ehlc/io/base/config.h"
#include "ehlc/rt/boundary.h"
#include "ehlc/rt/loop_stats.h"
#include "ehlc/rt/realtime_setup.h"
#include "ehlc/rt/spsc_ring.h"
#include "ehlc/rt/wake_word.h"

namespace ehlc::io {

enum class LinkTiming : std::uint8_t { kStepped, kRealtime };
/// `--timing` of the DDS nodes.
inline constexpr Named<LinkTiming> kTimingNames[] = {{"stepped", LinkTiming::kStepped},
                                                     {"realtime", LinkTiming::kRealtime}};

/// When a real-time tick starts: on its state's arrival (the phase offset its latest start),
/// or at the phase offset after the state's expected arrival.
enum class TickStart : std::uint8_t { kArrival, kPhase };
/// `--tick` of the controller nodes.
inline constexpr Named<TickStart> kTickStartNames[] = {{"arrival", TickStart::kArrival}, {"phase", TickStart::kPhase}};

/// Realtime: who takes the states and hands them to the fast thread.
enum class StateHandoff : std::uint8_t {
  kReceiveThread,  ///< the transport's receiving thread (Cyclone's, a listener), where it can;
                   ///< the state thread then only takes setpoints and the stop
  kStateThread,    ///< the state thread, woken by the state reader's waitset
};
/// `--handoff` of the controller nodes.
inline constexpr Named<StateHandoff> kStateHandoffNames[] = {{"receive-thread", StateHandoff::kReceiveThread},
                                                             {"state-thread", StateHandoff::kStateThread}};

/// A state as the I/O thread hands it to the fast thread.
struct StateSample {
  control::SensorFrame frame;
  std::int64_t taken_ns = 0;  ///< CLOCK_MONOTONIC when the I/O thread took it from the transport
};

/// A command as the fast thread hands it to the I/O thread.
struct CommandSample {
  std::uint64_t tick = 0;
  std::uint64_t state_sequence = 0;  ///< the state it answers
  control::Command command;
  std::int64_t state_taken_ns = 0;  ///< when the I/O thread took that state
  std::int64_t tick_read_ns = 0;    ///< when the fast thread read it
  std::int64_t pushed_ns = 0;       ///< when the fast thread handed the command on
};

/// The two rings and the fast thread's side of them.
class PlantLink final : public rt::PlantIo {
 public:
  static constexpr std::size_t kCapacity = 1024;

  /// first_sequence: the plant's sequence number of tick 0 (stepped).
  explicit PlantLink(LinkTiming timing, std::uint64_t first_sequence = 0) noexcept
      : timing_(timing), first_sequence_(first_sequence) {}

  // [rt-begin] the fast thread, every tick
  /// Realtime, before the tick: sleeps to `deadline_ns`, or with tick_on_arrival() until the
  /// I/O thread has handed on state first_sequence + tick (or a later one), the deadline the
  /// latest. Returns when the tick was due: the state's handoff, if it came first.
  std::int64_t wait_from_rt(std::uint64_t tick, std::int64_t deadline_ns) noexcept override;
  /// Stepped: waits (yielding) for state first_sequence + tick, or returns false once stop()
  /// was called. Realtime: the newest state that has arrived since the last tick, if any.
  bool read_from_rt(std::uint64_t tick, control::SensorFrame& out) noexcept override;
  /// Hands the command on and wakes the I/O thread's command side; a full ring drops it and
  /// counts it.
  void write_from_rt(std::uint64_t tick, const control::Command& command) noexcept override;
  /// Once stop() was called.
  [[nodiscard]] bool ended_from_rt() const noexcept override { return stopped(); }
  // [rt-end]

  /// Realtime, before the run: the fast thread wakes on the arrival of its tick's state,
  /// tick t's being the plant's sequence `first_sequence` + t.
  void tick_on_arrival(std::uint64_t first_sequence) noexcept {
    first_sequence_ = first_sequence;
    on_arrival_ = true;
  }
  [[nodiscard]] bool ticks_on_arrival() const noexcept { return on_arrival_; }

  /// I/O thread: a state from the transport, in sequence. False (counted) when the ring is
  /// full. Wakes the fast thread if it waits for it.
  bool push_state_from_io(const StateSample& s) noexcept;
  /// I/O thread: the next command for the transport.
  std::optional<CommandSample> pop_command_from_io() noexcept { return commands_.try_pop(); }
  /// Raised by every command written (and by wake_command_side()): the command side sleeps on it.
  [[nodiscard]] rt::WakeWord& command_word() noexcept { return command_word_; }
  /// Any thread: wakes the command side (to stop it).
  void wake_command_side() noexcept { command_word_.raise_from_rt(); }
  /// Sleeps the fast thread woke from (tick on arrival) so far; a relaxed read.
  [[nodiscard]] std::uint64_t arrival_sleeps() const noexcept { return state_word_.sleeps(); }

  /// Any thread: the plant is gone (or the run was stopped); stepped reads stop waiting.
  void stop() noexcept { stopped_.store(true, std::memory_order_release); }
  [[nodiscard]] bool stopped() const noexcept { return stopped_.load(std::memory_order_acquire); }

  /// States dropped because the fast thread lagged (I/O side's count).
  [[nodiscard]] std::uint64_t state_overflows() const noexcept { return states_.overflows(); }
  /// Commands dropped because the I/O thread lagged (fast side's count).
  [[nodiscard]] std::uint64_t command_overflows() const noexcept { return commands_.overflows(); }
  /// States the fast thread skipped: stale duplicates (stepped) or overtaken by newer ones (realtime).
  [[nodiscard]] std::uint64_t states_skipped() const noexcept { return skipped_.load(std::memory_order_relaxed); }

 private:
  LinkTiming timing_;
  std::uint64_t first_sequence_;
  rt::SpscRing<StateSample, kCapacity> states_;
  rt::SpscRing<CommandSample, kCapacity> commands_;
  std::atomic<bool> stopped_{false};
  std::atomic<std::uint64_t> skipped_{0};          // written by the fast thread only
  bool on_arrival_ = false;                        // set before the run
  rt::WakeWord state_word_;                        // raised per state pushed; the fast thread sleeps on it
  std::atomic<std::uint64_t> newest_pushed_{0};    // 1 + the newest state's sequence pushed; 0: none
  std::atomic<std::int64_t> newest_pushed_ns_{0};  // when the I/O thread took it (stored before the above)
  rt::WakeWord command_word_;                      // raised per command pushed; the command side sleeps on it
  StateSample last_{};                             // fast thread only
  bool have_last_ = false;
  std::int64_t read_ns_ = 0;
};

/// Setpoints from another participant (the setpoint topic), as the runtime's setpoint boundary
/// sees them: the I/O thread pushes each into a lock-free ring, the fast thread follows the
/// newest. Until the first arrives it follows `before`, the scenario's reference.
/// A setpoint from the topic, and the run's tick it applies at (0: at once).
struct TimedSetpoint {
  control::Setpoint setpoint;
  std::uint64_t apply_tick = 0;
};

class SetpointLink final : public rt::SetpointSource {
 public:
  explicit SetpointLink(rt::SetpointSource& before) noexcept : before_(before) {}

  // [rt-begin] the fast thread, every tick
  control::Setpoint setpoint_from_rt(std::uint64_t tick) noexcept override;
  // [rt-end]

  /// I/O thread: a setpoint from the transport; false (counted) when the ring is full.
  bool push_from_io(const TimedSetpoint& s) noexcept { return ring_.try_push(s); }
  /// Setpoints the fast thread has taken (fast side's count; relaxed read elsewhere).
  [[nodiscard]] std::uint64_t taken() const noexcept { return taken_.load(std::memory_order_relaxed); }
  /// Of those, the ones taken after their tick (they came late, or behind a later one).
  [[nodiscard]] std::uint64_t late() const noexcept { return late_.load(std::memory_order_relaxed); }

 private:
  rt::SetpointSource& before_;
  rt::SpscRing<TimedSetpoint, 256> ring_;
  TimedSetpoint pending_{};  // the ring's head, taken early: held until its tick
  bool have_pending_ = false;
  std::atomic<std::uint64_t> late_{0};
  control::Setpoint newest_{};
  bool have_ = false;
  std::atomic<std::uint64_t> taken_{0};
};

/// What the I/O thread talks to. Called from the I/O thread only.
class Transport {
 public:
  Transport() = default;
  Transport(const Transport&) = delete;
  Transport& operator=(const Transport&) = delete;
  virtual ~Transport() = default;
  /// Returns when a state may have arrived, or at `until_ns` (CLOCK_MONOTONIC) at the latest.
  virtual void wait_until(std::int64_t until_ns) = 0;
  /// Takes every state that has arrived for this axis from the plant, oldest first, into `on`:
  /// only the bound plant's, in sequence (a transport refuses the others before the ring).
  virtual void take_states(const std::function<void(const control::SensorFrame&)>& on) = 0;
  /// Sends a command. Realtime: called from the command thread while another (the state
  /// thread) calls wait_until, take_states and take_setpoints.
  virtual void write_command(const CommandSample& c) = 0;
  /// Any thread: makes a wait_until in progress (or the next) return now.
  virtual void interrupt() {}
  /// Takes every setpoint that has arrived for this axis, oldest first, into `on` (a transport
  /// without a setpoint topic has none).
  virtual void take_setpoints(const std::function<void(const TimedSetpoint&)>& on) { (void)on; }
  /// Realtime, the state handoff on arrival: from now on `on_data` is called on the transport's
  /// own receiving thread as states arrive (it then calls take_states), and wait_until no
  /// longer returns for states. False where the transport cannot; then nothing changed.
  virtual bool call_on_states(std::function<void()> on_data) {
    (void)on_data;
    return false;
  }
  /// Undoes call_on_states: returns once no call of `on_data` is in progress or will come.
  virtual void stop_calling_on_states() {}
};

/// The I/O thread's figures, read once it has stopped.
/// A thread's own use of the CPU, from getrusage(RUSAGE_THREAD) at its start and its end.
struct ThreadUse {
  std::int64_t cpu_ns = 0;        ///< user + system
  std::int64_t wall_ns = 0;       ///< from its start to its end
  std::uint64_t voluntary = 0;    ///< context switches: it slept (a wake-up each)
  std::uint64_t involuntary = 0;  ///< it was preempted
  [[nodiscard]] double cpu_share() const noexcept {
    return wall_ns > 0 ? static_cast<double>(cpu_ns) / static_cast<double>(wall_ns) : 0.0;
  }
  [[nodiscard]] double wakeups_per_s() const noexcept {
    return wall_ns > 0 ? static_cast<double>(voluntary) * 1e9 / static_cast<double>(wall_ns) : 0.0;
  }
};

struct PumpStats {
  /// The I/O threads' own use: the state side (waitset, take, the handoff) and the command side
  /// (the command ring -> dds_write). Stepped runs one thread for both: it is in `commands_use`.
  ThreadUse states_use, commands_use;
  /// With the handoff on the receive thread (StateHandoff::kReceiveThread): the CPU its calls
  /// took there (CLOCK_THREAD_CPUTIME_ID around each; no wake-up of their own), and how many.
  std::int64_t receive_cpu_ns = 0;
  std::uint64_t receive_calls = 0;
  std::uint64_t states = 0;
  std::uint64_t commands = 0;
  /// The controller's own added latency per command: from the later of (state taken, tick
  /// read) to the command handed to the transport's write (the phase offset left out).
  rt::LatencyHistogram added_latency;
  /// From the fast thread's push to the transport's write: the handoff alone.
  rt::LatencyHistogram handoff;
  /// From the state taken to the tick that read it: the phase (about the phase offset when
  /// the loop is phased right; negative values count as 0).
  rt::LatencyHistogram phase;
  std::int64_t first_state_ns = 0;  ///< when the first state was taken (0: none)
  // What was lost, refused and out of sequence is the transport's to count: it knows whose
  // samples they are (ControllerTransport::stream(), dds/transport.h).
};

/// Runs the I/O: states from the transport into the link, commands from the link to the
/// transport. An exception from the transport stops the link and is rethrown by join().
///
///   realtime  two threads that sleep until there is work: the state thread ("ehlc-io-state")
///             on the transport's wait (a waitset on the state reader), woken per state, or,
///             with StateHandoff::kReceiveThread where the transport can, the transport's own
///             receiving thread handing each state on (Transport::call_on_states) and the state
///             thread woken for setpoints and the stop alone; the command thread ("ehlc-io") on
///             the link's command word, woken per command. No timer, no poll.
///   stepped   one thread ("ehlc-io") for both that polls the command ring every `poll_ns`
///             while it waits for states: a simulation that runs as fast as it can, where on
///             this VM a sleep and a wake-up per step cost more than the poll (docs/dds.md).
/// Where the I/O threads run and at what priority (rt/realtime_setup.h), applied at their start.
struct IoPlacement {
  rt::ThreadRealtimeConfig commands;  ///< the command thread (stepped: the one thread)
  rt::ThreadRealtimeConfig states;    ///< the state thread (realtime)
};

class IoPump {
 public:
  /// What of `placement` was and was not applied is in report() once the threads have started.
  /// `setpoints`: where the transport's setpoints go (none: not taken).
  IoPump(PlantLink& link, Transport& transport, LinkTiming timing, std::int64_t poll_ns = 20'000,
         const IoPlacement& placement = {}, SetpointLink* setpoints = nullptr,
         StateHandoff handoff = StateHandoff::kStateThread);
  IoPump(const IoPump&) = delete;
  IoPump& operator=(const IoPump&) = delete;
  ~IoPump();

  /// Sends the commands still in the ring, stops the thread, rethrows its failure.
  void join();
  /// Valid after join(); first_state_ns may be read while running (atomic copy).
  [[nodiscard]] const PumpStats& stats() const noexcept { return stats_; }
  /// When the first state was taken, 0 until then (any thread).
  [[nodiscard]] std::int64_t first_state_ns() const noexcept { return first_state_.load(std::memory_order_acquire); }
  /// When the newest state was taken, 0 until then (any thread).
  [[nodiscard]] std::int64_t last_state_ns() const noexcept { return last_state_.load(std::memory_order_acquire); }

  /// The first kArrivals states' arrivals, for phasing a loop on them (any thread): each state
  /// taken at t with sequence s says the plant's clock is at most t - s x period; the earliest
  /// bound is the one least delayed by the transport and the I/O thread.
  static constexpr std::size_t kArrivals = 64;
  [[nodiscard]] std::size_t arrivals() const noexcept { return arrivals_.load(std::memory_order_acquire); }
  /// min over the arrivals so far of (taken - sequence x period): the time of the plant's
  /// sequence 0 as the earliest arrival places it. 0 before the first.
  [[nodiscard]] std::int64_t earliest_origin_ns(std::int64_t period_ns) const noexcept;
  /// The I/O threads' real-time setup (the command thread's; the state thread's lines are
  /// added where they differ), valid after join().
  [[nodiscard]] const rt::RealtimeReport& report() const noexcept { return report_; }
  /// States taken so far (any thread).
  [[nodiscard]] std::uint64_t states_taken() const noexcept { return states_taken_.load(std::memory_order_relaxed); }
  /// Whether the states are handed on by the transport's receiving thread (after the start).
  [[nodiscard]] bool hands_on_receive_thread() const noexcept { return on_receive_.load(std::memory_order_acquire); }

 private:
  void stop_threads() noexcept;
  void polling_loop();  // stepped
  void state_loop();    // realtime
  void command_loop();  // realtime
  void take_states();
  void take_states_on_receive() noexcept;  // the transport's receiving thread
  void hand_on_state(const control::SensorFrame& f);
  void hand_back_states() noexcept;  // the state thread's
  bool send();
  void run_guarded(void (IoPump::*loop)(), const char* name, rt::RealtimeReport& report) noexcept;

  PlantLink& link_;
  Transport& transport_;
  LinkTiming timing_;
  std::int64_t poll_ns_;
  SetpointLink* setpoints_;
  std::atomic<bool> done_{false};
  std::atomic<std::int64_t> first_state_{0};
  std::atomic<std::uint64_t> states_taken_{0};
  std::atomic<std::int64_t> last_state_{0};
  struct Arrival {
    std::uint64_t sequence = 0;
    std::int64_t taken_ns = 0;
  };
  std::array<Arrival, kArrivals> arrival_{};  // written by the I/O thread before arrivals_ counts it
  std::atomic<std::size_t> arrivals_{0};
  std::unique_ptr<PumpStats> stats_holder_;
  PumpStats& stats_;
  std::exception_ptr failure_;          // the command (or polling) thread's
  std::exception_ptr state_failure_;    // the state thread's
  std::exception_ptr receive_failure_;  // the receiving thread's (its calls are one at a time)
  std::atomic<bool> on_receive_{false};
  StateHandoff handoff_;
  IoPlacement placement_;
  rt::RealtimeReport report_;
  rt::RealtimeReport state_report_;
  std::thread thread_;
  std::thread state_thread_;  // realtime only
};

}  // namespace ehlc::io
