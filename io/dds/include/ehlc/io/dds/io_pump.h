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
//              arrived and never waits; a tick without a fresh one is a sensor miss and the
//              last state is held (the runtime counts it).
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

namespace ehlc::io {

enum class LinkTiming : std::uint8_t { kStepped, kRealtime };
/// `--timing` of the DDS nodes.
inline constexpr Named<LinkTiming> kTimingNames[] = {{"stepped", LinkTiming::kStepped},
                                                     {"realtime", LinkTiming::kRealtime}};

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
  /// Stepped: waits (yielding) for state first_sequence + tick, or returns false once stop()
  /// was called. Realtime: the newest state that has arrived since the last tick, if any.
  bool read_from_rt(std::uint64_t tick, control::SensorFrame& out) noexcept override;
  /// Hands the command on; a full ring drops it and counts it.
  void write_from_rt(std::uint64_t tick, const control::Command& command) noexcept override;
  /// Once stop() was called.
  [[nodiscard]] bool ended_from_rt() const noexcept override { return stopped(); }
  // [rt-end]

  /// I/O thread: a state from the transport. False (counted) when the ring is full.
  bool push_state_from_io(const StateSample& s) noexcept { return states_.try_push(s); }
  /// I/O thread: the next command for the transport.
  std::optional<CommandSample> pop_command_from_io() noexcept { return commands_.try_pop(); }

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
  std::atomic<std::uint64_t> skipped_{0};  // written by the fast thread only
  StateSample last_{};                     // fast thread only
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
  /// Sends a command.
  virtual void write_command(const CommandSample& c) = 0;
  /// Takes every setpoint that has arrived for this axis, oldest first, into `on` (a transport
  /// without a setpoint topic has none).
  virtual void take_setpoints(const std::function<void(const TimedSetpoint&)>& on) { (void)on; }
};

/// The I/O thread's figures, read once it has stopped.
struct PumpStats {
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

/// When the I/O thread polls for the command without sleeping: around each tick of the loop's
/// schedule (IoPump::spin_around_ticks), from before_ns before it to for_ns after it, until
/// that tick's command is there. It saves the poll interval and the wake-up, for a thread that
/// may spin (a real-time one); for_ns = 0: never.
struct SpinWindow {
  std::int64_t before_ns = 0;
  std::int64_t for_ns = 0;
};

/// Runs the I/O thread: states from the transport into the link, commands from the link to
/// the transport, polling the command ring every `poll_ns` while it waits for states. An
/// exception from the transport stops the link and is rethrown by join().
class IoPump {
 public:
  /// `placement` is applied to the I/O thread at its start (rt/realtime_setup.h); what was and
  /// was not applied is in report() once it has started.
  /// `setpoints`: where the transport's setpoints go (none: not taken).
  IoPump(PlantLink& link, Transport& transport, std::int64_t poll_ns = 20'000,
         const rt::ThreadRealtimeConfig& placement = {}, SpinWindow spin = {}, SetpointLink* setpoints = nullptr);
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
  /// The loop's tick times, tick0_ns + k period_ns, around which it spins (SpinWindow); any thread.
  void spin_around_ticks(std::int64_t tick0_ns, std::int64_t period_ns) noexcept;

  /// The first kArrivals states' arrivals, for phasing a loop on them (any thread): each state
  /// taken at t with sequence s says the plant's clock is at most t - s x period; the earliest
  /// bound is the one least delayed by the transport and the I/O thread.
  static constexpr std::size_t kArrivals = 64;
  [[nodiscard]] std::size_t arrivals() const noexcept { return arrivals_.load(std::memory_order_acquire); }
  /// min over the arrivals so far of (taken - sequence x period): the time of the plant's
  /// sequence 0 as the earliest arrival places it. 0 before the first.
  [[nodiscard]] std::int64_t earliest_origin_ns(std::int64_t period_ns) const noexcept;
  /// The I/O thread's real-time setup, valid after join().
  [[nodiscard]] const rt::RealtimeReport& report() const noexcept { return report_; }
  /// States taken so far (any thread).
  [[nodiscard]] std::uint64_t states_taken() const noexcept { return states_taken_.load(std::memory_order_relaxed); }

 private:
  void loop();
  [[nodiscard]] std::int64_t next_wake(std::int64_t now, bool sent, std::int64_t& served_tick) const noexcept;

  PlantLink& link_;
  Transport& transport_;
  std::int64_t poll_ns_;
  SpinWindow spin_;
  SetpointLink* setpoints_;
  std::atomic<std::int64_t> tick0_ns_{0};
  std::atomic<std::int64_t> tick_period_ns_{0};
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
  std::exception_ptr failure_;
  rt::ThreadRealtimeConfig placement_;
  rt::RealtimeReport report_;
  std::thread thread_;
};

}  // namespace ehlc::io
